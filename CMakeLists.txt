cmake_minimum_required(VERSION 3.25)
project(platoon LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PLATOON_TESTS "Build the tests" ON)
option(PLATOON_BENCH "Build the benchmarks" ON)
option(PLATOON_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PLATOON_FUZZ "Build the libFuzzer target (needs clang)" OFF)

if(PLATOON_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PLATOON_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)
# The exact searches count set bits in their inner loops; without the instruction,
# std::popcount becomes a library call. Used only where the build machine runs it.
include(CheckCXXSourceRuns)
set(CMAKE_REQUIRED_FLAGS -mpopcnt)
check_cxx_source_runs("int main(int argc, char**) { return __builtin_popcount(unsigned(argc)) == 1 ? 0 : 1; }"
                      PLATOON_HAS_POPCNT)
unset(CMAKE_REQUIRED_FLAGS)
if(PLATOON_HAS_POPCNT)
  add_compile_options(-mpopcnt)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports std::string copies inside libstdc++ as overlapping (a known false positive).
  add_compile_options(-Wno-restrict)
endif()

find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CBC REQUIRED IMPORTED_TARGET cbc osi-clp)

# The one shared game model: knows no solver.
add_library(platoon_model
  model/road_tree.cpp model/json_reader.cpp model/instance.cpp model/game.cpp
  model/evaluation.cpp model/game_state.cpp model/generator.cpp model/subgames.cpp model/nfg_export.cpp)
target_include_directories(platoon_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(platoon_model PUBLIC Boost::boost nlohmann_json::nlohmann_json)

# Every solver family, each in its own folder, found through the registry.
add_library(platoon_solvers
  solvers/registry.cpp solvers/solution_json.cpp
  solvers/best_response/best_response.cpp
  solvers/exact/dynamic_program.cpp solvers/exact/lagrangian.cpp
  solvers/enumeration/enumerate.cpp
  solvers/milp/milp.cpp)
target_link_libraries(platoon_solvers PUBLIC platoon_model Threads::Threads)
# CBC stays behind solvers/milp/: only that folder includes COIN-OR headers.
target_link_libraries(platoon_solvers PRIVATE PkgConfig::CBC)

# The study harness, shared by the command, the tests and the benchmarks.
add_library(platoon_study bench/study/study.cpp)
target_link_libraries(platoon_study PUBLIC platoon_solvers)

add_library(platoon_cli_lib cli/commands.cpp)
target_link_libraries(platoon_cli_lib PUBLIC platoon_study CLI11::CLI11)
# Debian's interpreter, which has python3-matplotlib (a pyenv python3 on PATH would not).
set(PLATOON_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with matplotlib, for the study's plots")
target_compile_definitions(platoon_cli_lib PRIVATE
  PLATOON_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/bench/plot_study.py" PLATOON_PYTHON="${PLATOON_PYTHON}")

add_executable(platoon cli/main.cpp)
target_link_libraries(platoon PRIVATE platoon_cli_lib)

if(PLATOON_FUZZ)
  add_executable(platoon_fuzz fuzz/fuzz_inputs.cpp)
  target_link_libraries(platoon_fuzz PRIVATE platoon_study)
  target_link_options(platoon_fuzz PRIVATE -fsanitize=fuzzer)
endif()
if(PLATOON_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PLATOON_BENCH)
  add_subdirectory(bench)
endif()
