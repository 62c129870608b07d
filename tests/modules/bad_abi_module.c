/* Test fixture: a module that claims ABI version 999. */
#include "backends/lmm_module.h"

static const lmm_module_v1 kTable = {999u, sizeof(lmm_module_v1), "bad-abi", "0", "", 0,
                                     0, 0, 0, 0, 0, 0, 0};

__attribute__((visibility("default"))) const lmm_module_v1* lmm_module_entry_v1(void) {
  return &kTable;
}
