find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(platoon_tests
  model/road_tree_test.cpp model/instance_test.cpp model/potential_test.cpp
  model/game_state_test.cpp model/hand_worked_test.cpp model/nfg_export_test.cpp model/numerics_test.cpp
  model/players_test.cpp model/mixed_profile_test.cpp solvers/best_response_test.cpp solvers/exact_test.cpp solvers/conformance_test.cpp
  $<$<TARGET_EXISTS:platoon_family_markov>:solvers/markov_test.cpp>
  $<$<TARGET_EXISTS:platoon_family_fleet>:solvers/fleet_test.cpp>
  $<$<TARGET_EXISTS:platoon_family_logit>:solvers/logit_test.cpp>
  study/study_test.cpp study/distributed_test.cpp study/worst_case_test.cpp cli/cli_test.cpp support.cpp)
target_include_directories(platoon_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(platoon_tests PRIVATE platoon_cli_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(platoon_tests PRIVATE
  PLATOON_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PLATOON_BINARY="$<TARGET_FILE:platoon>"
  PLATOON_MPIEXEC="$<$<BOOL:${PLATOON_WITH_MPI}>:${MPIEXEC_EXECUTABLE}>")
add_dependencies(platoon_tests platoon)
gtest_discover_tests(platoon_tests DISCOVERY_TIMEOUT 60)
