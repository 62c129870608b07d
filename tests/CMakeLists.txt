find_package(Catch2 2 REQUIRED)
include(Catch)
file(GLOB LMM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(LMM_SANITIZE_THREAD)
  # ThreadSanitizer (the `tsan` preset, tools/ci.sh): only the cases that
  # query one module context from several threads or run the fill stage on
  # several threads, in a binary of their own, so that the build skips CGAL
  # (lmm_silhouette), the lmm program, lmm bench, the GPU modules and the
  # other test files. Left out: the [package] cases (they install the whole
  # build, which this one is not) and the [cli] ones (they run the program).
  set(LMM_TEST_TARGET lmm_tsan_tests)
  set(LMM_TEST_SOURCES main.cpp test_util.cpp test_threads.cpp test_modules.cpp
                       test_fill_streams.cpp test_lmm.cpp test_lightmesh_store.cpp)
  list(TRANSFORM LMM_TEST_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
  add_executable(${LMM_TEST_TARGET} ${LMM_TEST_SOURCES})
  # TBB's ordering made visible to TSan (tsan/tbb_tsan.cpp says how); linked
  # first, so that its wrappers of libtbb's pool calls come before libtbb's.
  add_library(lmm_tsan_tbb SHARED tsan/tbb_tsan.cpp)
  target_link_libraries(lmm_tsan_tbb PRIVATE TBB::tbb ${CMAKE_DL_LIBS})
  target_link_libraries(${LMM_TEST_TARGET} PRIVATE lmm_tsan_tbb lmm_pipeline lmm_core Catch2::Catch2 tinyexr::tinyexr PkgConfig::STB)
  set(LMM_TEST_SPEC "~[package]~[cli]")
else()
  set(LMM_TEST_TARGET lmm_tests)
  add_executable(${LMM_TEST_TARGET} ${LMM_TEST_SOURCES})
  target_link_libraries(${LMM_TEST_TARGET} PRIVATE lmm_bench lmm_pipeline lmm_core lmm_silhouette Catch2::Catch2 tinyexr::tinyexr PkgConfig::STB)
  set(LMM_TEST_SPEC "")
endif()
target_compile_definitions(${LMM_TEST_TARGET} PRIVATE
  LMM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  LMM_BINARY="$<TARGET_FILE:lmm>"
  LMM_SCENES_DIR="${CMAKE_SOURCE_DIR}/scenes")
if(NOT LMM_SANITIZE_THREAD)  # the tsan subset runs neither the program nor the benchmark scenes
  add_dependencies(${LMM_TEST_TARGET} lmm scenes)
endif()
# A test that cannot run here (e.g. no GPU back end: its probe failed) prints
# LMM_SKIP_TEST (tests/test_util.h) and CTest reports it Skipped, not passed.
catch_discover_tests(${LMM_TEST_TARGET} TEST_SPEC ${LMM_TEST_SPEC}
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                     PROPERTIES SKIP_REGULAR_EXPRESSION "LMM_SKIP_TEST: ")

# A module fixture, fixtures/lmm_test_NAME.so from SOURCE with INCLUDE_DIR
# on its include path: kept out of the module folder, built before the tests.
function(lmm_test_module name source include_dir)
  add_library(lmm_test_${name} MODULE ${source})
  target_include_directories(lmm_test_${name} PRIVATE ${include_dir})
  set_target_properties(lmm_test_${name} PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
  add_dependencies(${LMM_TEST_TARGET} lmm_test_${name})
endfunction()
# The loader's error paths.
foreach(fixture bad_abi no_symbol unusable)
  lmm_test_module(${fixture} modules/${fixture}_module.c ${CMAKE_SOURCE_DIR})
endforeach()
# The reference module built without the transparency capability: exercises
# the host's transmittance pass for modules that ignore glass.
lmm_test_module(opaque ${CMAKE_SOURCE_DIR}/backends/reference/reference_module.c
                ${CMAKE_SOURCE_DIR}/backends)
target_compile_definitions(lmm_test_opaque PRIVATE REF_OPAQUE_ONLY)
target_link_libraries(lmm_test_opaque PRIVATE m)
# ABI 1.4 declarations (options, a host setting, an alias), and a table whose
# option name the host must refuse.
foreach(fixture declares bad_option)
  lmm_test_module(${fixture} modules/declares_module.c ${CMAKE_SOURCE_DIR})
  set_target_properties(lmm_test_${fixture} PROPERTIES C_STANDARD 11)
endforeach()
target_compile_definitions(lmm_test_bad_option PRIVATE BAD_OPTION_NAME)
# Modules built from older contract headers (ABI 1.0 and 1.2): the reference
# module of that time, which must still load and give the same image.
foreach(abi 1_0 1_2)
  lmm_test_module(abi_${abi} modules/old_reference_module.c
                  ${CMAKE_CURRENT_SOURCE_DIR}/modules/abi_${abi})
  target_link_libraries(lmm_test_abi_${abi} PRIVATE m)
  set_target_properties(lmm_test_abi_${abi} PROPERTIES C_STANDARD 11 C_EXTENSIONS OFF)
endforeach()
add_dependencies(${LMM_TEST_TARGET} lmm_module_embree lmm_module_reference)
if(TARGET lmm_module_gl_shadowmap AND NOT LMM_SANITIZE_THREAD)
  add_dependencies(${LMM_TEST_TARGET} lmm_module_gl_shadowmap)
endif()
target_compile_definitions(${LMM_TEST_TARGET} PRIVATE
  LMM_MODULE_DIR="${CMAKE_BINARY_DIR}/lib/lmm/modules"
  LMM_FIXTURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/fixtures"
  LMM_CMAKE_COMMAND="${CMAKE_COMMAND}"
  LMM_BUILD_DIR="${CMAKE_BINARY_DIR}")  # installed to a temp prefix by test_modules.cpp
if(TARGET lmm_module_vk_shadowvolume AND NOT LMM_SANITIZE_THREAD)  # not built without Vulkan headers / glslang
  add_dependencies(${LMM_TEST_TARGET} lmm_module_vk_shadowvolume)
endif()

if(LMM_SANITIZE_THREAD)
  return()  # the MPI tests below are not part of the tsan subset
endif()
# MPI (docs/mpi.md): 2 ranks against one process, and failing ranks. The
# script exits 77 (skipped, with its reason) without MPI or mpirun.
# Not under the sanitizers: OpenMPI's own allocations at exit are not ours to
# judge (LeakSanitizer), and this was not tried; the release build runs them.
set(LMM_MPI_TESTS "${LMM_HAVE_MPI}")
if(LMM_SANITIZE)
  set(LMM_MPI_TESTS "SANITIZE")
endif()
foreach(case same-rt same-lmm-embree same-lmm-gl same-aa same-aa-light fail-missing fail-module
             fail-mismatch fail-options)
  add_test(NAME mpi.${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_render.sh ${case} $<TARGET_FILE:lmm>
                   "${LMM_MPIEXEC}" "${LMM_MPI_TESTS}" ${CMAKE_SOURCE_DIR}/scenes
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi)
  set_tests_properties(mpi.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
# lmm bench on 2 ranks against one process, and failing ranks (mpi_bench.sh).
foreach(case bench-same bench-fail-module bench-fail-mismatch bench-fail-options bench-fail-dies)
  add_test(NAME mpi.${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_bench.sh ${case} $<TARGET_FILE:lmm>
                   "${LMM_MPIEXEC}" "${LMM_MPI_TESTS}" ${CMAKE_SOURCE_DIR}/scenes
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi)
  set_tests_properties(mpi.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
