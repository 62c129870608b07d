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

# Module fixtures for the loader's error paths, kept out of the module folder.
foreach(fixture bad_abi no_symbol unusable)
  add_library(lmm_test_${fixture} MODULE modules/${fixture}_module.c)
  target_include_directories(lmm_test_${fixture} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(lmm_test_${fixture} PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
  add_dependencies(${LMM_TEST_TARGET} lmm_test_${fixture})
endforeach()
# The reference module built without the transparency capability: exercises
# the host's transmittance pass for modules that ignore glass.
add_library(lmm_test_opaque MODULE ${CMAKE_SOURCE_DIR}/backends/reference/reference_module.c)
target_include_directories(lmm_test_opaque PRIVATE ${CMAKE_SOURCE_DIR}/backends)
target_compile_definitions(lmm_test_opaque PRIVATE REF_OPAQUE_ONLY)
target_link_libraries(lmm_test_opaque PRIVATE m)
set_target_properties(lmm_test_opaque PROPERTIES PREFIX "" C_VISIBILITY_PRESET hidden
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
add_dependencies(${LMM_TEST_TARGET} lmm_test_opaque)
# ABI 1.4 declarations (options, a host setting, an alias), and a table whose
# option name the host must refuse.
foreach(fixture declares bad_option)
  add_library(lmm_test_${fixture} MODULE modules/declares_module.c)
  target_include_directories(lmm_test_${fixture} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(lmm_test_${fixture} PROPERTIES PREFIX "" C_STANDARD 11 C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
  add_dependencies(${LMM_TEST_TARGET} lmm_test_${fixture})
endforeach()
target_compile_definitions(lmm_test_bad_option PRIVATE BAD_OPTION_NAME)
# Modules built from older contract headers (ABI 1.0 and 1.2): the reference
# module of that time, which must still load and give the same image.
foreach(abi 1_0 1_2)
  add_library(lmm_test_abi_${abi} MODULE modules/old_reference_module.c)
  target_include_directories(lmm_test_abi_${abi} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/modules/abi_${abi})
  target_link_libraries(lmm_test_abi_${abi} PRIVATE m)
  set_target_properties(lmm_test_abi_${abi} PROPERTIES PREFIX "" C_STANDARD 11 C_EXTENSIONS OFF C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
  add_dependencies(${LMM_TEST_TARGET} lmm_test_abi_${abi})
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
foreach(case same-rt same-lmm-embree same-lmm-gl same-aa fail-missing fail-module fail-mismatch)
  add_test(NAME mpi.${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_render.sh ${case} $<TARGET_FILE:lmm>
                   "${LMM_MPIEXEC}" "${LMM_MPI_TESTS}" ${CMAKE_SOURCE_DIR}/scenes
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi)
  set_tests_properties(mpi.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
# lmm bench on 2 ranks against one process, and failing ranks (mpi_bench.sh).
foreach(case bench-same bench-fail-module bench-fail-mismatch bench-fail-dies)
  add_test(NAME mpi.${case}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_bench.sh ${case} $<TARGET_FILE:lmm>
                   "${LMM_MPIEXEC}" "${LMM_MPI_TESTS}" ${CMAKE_SOURCE_DIR}/scenes
                   ${CMAKE_CURRENT_BINARY_DIR}/mpi)
  set_tests_properties(mpi.${case} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()
