/* Test fixture: a shared library that is not an lmm module (no entry symbol). */
__attribute__((visibility("default"))) int not_an_lmm_module(void) { return 42; }
