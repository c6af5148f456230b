find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(platoon_tests
  model/road_tree_test.cpp model/instance_test.cpp model/potential_test.cpp
  model/game_state_test.cpp model/hand_worked_test.cpp model/nfg_export_test.cpp model/numerics_test.cpp
  model/players_test.cpp model/mixed_profile_test.cpp model/network_game_test.cpp model/network_instance_test.cpp solvers/best_response_test.cpp solvers/exact_test.cpp solvers/conformance_test.cpp
  $<$<TARGET_EXISTS:platoon_family_markov>:solvers/markov_test.cpp>
  $<$<TARGET_EXISTS:platoon_family_fleet>:solvers/fleet_test.cpp>
  $<$<TARGET_EXISTS:platoon_family_logit>:solvers/logit_test.cpp>
  study/study_test.cpp study/comparisons_test.cpp study/distributed_test.cpp study/worst_case_test.cpp cli/cli_test.cpp support.cpp)
target_include_directories(platoon_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(platoon_tests PRIVATE platoon_cli_lib platoon_network GTest::gtest GTest::gtest_main)
target_compile_definitions(platoon_tests PRIVATE
  PLATOON_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PLATOON_BINARY="$<TARGET_FILE:platoon>"
  PLATOON_MPIEXEC="$<$<BOOL:${PLATOON_WITH_MPI}>:${MPIEXEC_EXECUTABLE}>")
add_dependencies(platoon_tests platoon)
gtest_discover_tests(platoon_tests DISCOVERY_TIMEOUT 60)

# A study's summary.md recomputed from its runs.csv by an independent script (Debian's
# interpreter with SciPy), to the printed digits.
add_test(NAME study.summary_recomputed
         COMMAND ${PLATOON_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/study/recompute_summary.py $<TARGET_FILE:platoon>
                 ${CMAKE_BINARY_DIR}/recompute-summary)
set_tests_properties(study.summary_recomputed PROPERTIES TIMEOUT 300)

# The Python module's tests (pytest, Debian's interpreter) against the command, and the
# tutorials executed from a clean state: a notebook that breaks fails the build.
if(TARGET _platoon)
  add_dependencies(platoon_tests _platoon)  # `make test` builds what the tests import
  set(python_test_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "PLATOON_BINARY=$<TARGET_FILE:platoon>"
                      "PLATOON_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PLATOON_BUILD_DIR=${CMAKE_BINARY_DIR}" "PLATOON_FAIL_ON_SKIP=1"
                      "MPLBACKEND=Agg")
  if(PLATOON_SANITIZE)
    # The interpreter is not instrumented: the sanitizers' runtimes must be loaded before it
    # loads the module. Its own allocations live until exit, so leaks are not checked here
    # (the C++ tests check them).
    foreach(runtime asan ubsan)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${runtime}.so
                      OUTPUT_VARIABLE lib${runtime} OUTPUT_STRIP_TRAILING_WHITESPACE)
    endforeach()
    list(APPEND python_test_env "LD_PRELOAD=${libasan}:${libubsan}"
         "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1" "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  endif()
  add_test(NAME python.module
           COMMAND ${PLATOON_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 900)
  add_test(NAME python.tutorials
           COMMAND ${CMAKE_COMMAND} -E env ${python_test_env}
                   ${PLATOON_PYTHON} -m nbconvert --to notebook --execute --ExecutePreprocessor.timeout=600
                   --output-dir ${CMAKE_BINARY_DIR}/tutorials ${PROJECT_SOURCE_DIR}/docs/tutorials/01-first-steps.ipynb
                   ${PROJECT_SOURCE_DIR}/docs/tutorials/02-a-study-of-your-own.ipynb
                   ${PROJECT_SOURCE_DIR}/docs/tutorials/03-fleets-dynamics-logit.ipynb)
  set_tests_properties(python.tutorials PROPERTIES TIMEOUT 900)
  # Every shell and Python example of the manual, run against this build.
  add_test(NAME docs.examples COMMAND ${CMAKE_COMMAND} -E env ${python_test_env}
                                      ${PLATOON_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/run_doc_examples.py ${CMAKE_BINARY_DIR})
  set_tests_properties(docs.examples PROPERTIES TIMEOUT 900)
endif()
