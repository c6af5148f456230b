cmake_minimum_required(VERSION 3.25)
project(platoon LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The libraries are linked into the Python module (a shared object) as well as the command.
# Position-independent code lets the compiler assume any global function may be replaced at
# load time, which stops it inlining them within a file; nothing here is replaced, so say so.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)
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
  # Undefined behaviour stops the fuzzer (as in the sanitizer build) instead of printing a
  # line and going on, so a finding fails CI's fuzz stage.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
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

# Third-party engines, each behind its own option (scripts/install-deps.sh installs them all).
option(PLATOON_WITH_CBC "Build the MILP engine of the exact maximisers (COIN-OR CBC)" ON)
option(PLATOON_WITH_SUITESPARSE "Build the Markov chain analyses of the dynamics (SuiteSparse UMFPACK)" ON)

# The one shared game model: knows no solver.
add_library(platoon_model
  model/road_tree.cpp model/json_reader.cpp model/instance.cpp model/game.cpp model/players.cpp
  model/evaluation.cpp model/game_state.cpp model/generator.cpp model/subgames.cpp model/nfg_export.cpp
  model/exact_payoffs.cpp
  model/mixed_profile.cpp model/road_network.cpp model/network_game.cpp model/network_instance.cpp model/network_generator.cpp)
target_include_directories(platoon_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(platoon_model PUBLIC Boost::boost nlohmann_json::nlohmann_json)

# What every solver shares: the entry shape, limits and stop watch, options, reports.
add_library(platoon_solver_core solvers/solver.cpp solvers/report_format.cpp solvers/solution_json.cpp)
target_link_libraries(platoon_solver_core PUBLIC platoon_model Threads::Threads)

# The registry: names to plug-ins, for the command, the study, the tests and the benchmarks.
add_library(platoon_solvers solvers/registry.cpp)
target_link_libraries(platoon_solvers PUBLIC platoon_solver_core)

# The network game's solvers (docs/explanation/network-game.md): not yet behind the
# registry, whose entries take the one-origin game.
add_library(platoon_network solvers/network/network_dynamics.cpp)
target_link_libraries(platoon_network PUBLIC platoon_model)

# A solver family: one folder under solvers/ and one call here (plus its line in
# solvers/registry.cpp). OPTION is the CMake option guarding its third-party engine (the
# family is left out when it is off), PACKAGES that engine's pkg-config modules (linked
# privately: only the family's folder sees its headers), LIBRARIES libraries found by name
# where an engine has no pkg-config module, DEPENDS the families whose public
# headers it uses. The registry sees PLATOON_HAS_<NAME>.
function(platoon_solver_family name)
  cmake_parse_arguments(F "" "OPTION" "SOURCES;DEPENDS;PACKAGES;LIBRARIES" ${ARGN})
  if(F_OPTION AND NOT ${F_OPTION})
    message(STATUS "platoon: solver family ${name} left out (${F_OPTION} is OFF)")
    return()
  endif()
  foreach(dependency IN LISTS F_DEPENDS)
    if(NOT TARGET platoon_family_${dependency})
      message(STATUS "platoon: solver family ${name} left out (it needs family ${dependency})")
      return()
    endif()
  endforeach()
  add_library(platoon_family_${name} STATIC ${F_SOURCES})
  target_link_libraries(platoon_family_${name} PUBLIC platoon_solver_core)
  foreach(dependency IN LISTS F_DEPENDS)
    target_link_libraries(platoon_family_${name} PUBLIC platoon_family_${dependency})
  endforeach()
  if(F_PACKAGES)
    pkg_check_modules(PLATOON_PKG_${name} REQUIRED IMPORTED_TARGET ${F_PACKAGES})
    target_link_libraries(platoon_family_${name} PRIVATE PkgConfig::PLATOON_PKG_${name})
  endif()
  # Engines without pkg-config files (SuiteSparse on Debian 12): found by library name.
  foreach(library IN LISTS F_LIBRARIES)
    find_library(PLATOON_LIB_${library} ${library} REQUIRED)
    target_link_libraries(platoon_family_${name} PRIVATE ${PLATOON_LIB_${library}})
  endforeach()
  target_link_libraries(platoon_solvers PUBLIC platoon_family_${name})
  string(TOUPPER ${name} upper)
  target_compile_definitions(platoon_solvers PRIVATE PLATOON_HAS_${upper}=1)
endfunction()

platoon_solver_family(best_response SOURCES solvers/best_response/best_response.cpp)
platoon_solver_family(exact SOURCES solvers/exact/dynamic_program.cpp solvers/exact/lagrangian.cpp solvers/exact/local_moves.cpp
                      DEPENDS best_response)
platoon_solver_family(enumeration SOURCES solvers/enumeration/enumerate.cpp solvers/enumeration/listing_search.cpp
  solvers/enumeration/equilibrium_frontier.cpp DEPENDS exact best_response)
platoon_solver_family(milp SOURCES solvers/milp/milp.cpp DEPENDS best_response
                      OPTION PLATOON_WITH_CBC PACKAGES cbc osi-clp)
platoon_solver_family(markov SOURCES solvers/markov/revision_chain.cpp solvers/markov/sparse_lu.cpp
                      solvers/markov/vehicle_dynamics.cpp solvers/markov/random_order.cpp
                      solvers/markov/dynamics_report.cpp
                      DEPENDS exact best_response OPTION PLATOON_WITH_SUITESPARSE LIBRARIES umfpack)
# Fleet owners as players; its sink equilibria are the markov family's absorbed chains.
platoon_solver_family(fleet SOURCES solvers/fleet/fleet_response.cpp solvers/fleet/fleet_dynamics.cpp
                      solvers/fleet/fleet_enumerate.cpp DEPENDS enumeration markov)

# Logit equilibria: the path follower solves its systems by slot blocks (LAPACK's dense LU)
# and the markov family's UMFPACK;
# a mixed limit is settled by the best-response family's sweeps.
platoon_solver_family(logit SOURCES solvers/logit/logit.cpp solvers/logit/logit_path.cpp solvers/logit/qre_points.cpp
                      solvers/logit/slot_blocks.cpp DEPENDS markov best_response LIBRARIES lapack)
# Its engine ipopt (Debian coinor-libipopt-dev) behind its own option; only
# solvers/logit/logit_ipopt.cpp sees Ipopt's headers.
option(PLATOON_WITH_IPOPT "Build the logit solver's engine ipopt (Ipopt)" ON)
if(PLATOON_WITH_IPOPT AND TARGET platoon_family_logit)
  # Linked as libipopt alone, not with pkg-config's list: that names Debian's sequential
  # MUMPS directly, whose libdmumps_seq exports dummy MPI_Init, MPI_Comm_rank, MPI_Finalize
  # and MPI_Wtime. Ahead of libmpi among the program's own libraries they took the study's
  # MPI calls (mpirun runs hung). Loaded through libipopt, MUMPS comes after libmpi.
  pkg_check_modules(PLATOON_IPOPT REQUIRED ipopt)
  find_library(PLATOON_LIB_ipopt ipopt REQUIRED HINTS ${PLATOON_IPOPT_LIBRARY_DIRS})
  target_sources(platoon_family_logit PRIVATE solvers/logit/logit_ipopt.cpp)
  target_include_directories(platoon_family_logit SYSTEM PRIVATE ${PLATOON_IPOPT_INCLUDE_DIRS})
  target_compile_options(platoon_family_logit PRIVATE ${PLATOON_IPOPT_CFLAGS_OTHER})
  target_link_libraries(platoon_family_logit PRIVATE ${PLATOON_LIB_ipopt})
  target_compile_definitions(platoon_family_logit PRIVATE PLATOON_WITH_IPOPT=1)
elseif(TARGET platoon_family_logit)
  message(STATUS "platoon: the logit engine ipopt left out (PLATOON_WITH_IPOPT is OFF)")
endif()

# The study library: experiments over many instances, shared by the command, the fuzz
# target, the tests and the benchmarks.
add_library(platoon_study study/study.cpp study/study_files.cpp study/study_config.cpp study/summaries.cpp study/comparisons.cpp
  study/intervals.cpp study/plots.cpp
  study/merge.cpp study/worst_case.cpp)
target_link_libraries(platoon_study PUBLIC platoon_solvers)
# The worst-case search's global algorithms (`platoon search-worst`): NLopt, behind its own
# option. Only study/worst_nlopt.cpp sees its header; without it only random sampling runs.
option(PLATOON_WITH_NLOPT "Build the NLopt algorithms of the worst-case instance search" ON)
if(PLATOON_WITH_NLOPT)
  pkg_check_modules(PLATOON_NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx)
  target_sources(platoon_study PRIVATE study/worst_nlopt.cpp)
  target_link_libraries(platoon_study PRIVATE PkgConfig::PLATOON_NLOPT)
  target_compile_definitions(platoon_study PRIVATE PLATOON_HAS_NLOPT=1)
else()
  message(STATUS "platoon: NLopt algorithms of search-worst left out (PLATOON_WITH_NLOPT is OFF)")
endif()
# Studies over the ranks of an MPI launch (`mpirun -np K platoon study`): on when MPI is
# found (scripts/install-deps.sh installs Open MPI). Only study/ranks_mpi.cpp sees it;
# without it every process is rank 0 of 1 and nothing else changes.
find_package(MPI QUIET COMPONENTS CXX)
option(PLATOON_WITH_MPI "Spread studies over the ranks of an MPI launch (Open MPI)" ${MPI_CXX_FOUND})
if(PLATOON_WITH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_sources(platoon_study PRIVATE study/ranks_mpi.cpp)
  target_link_libraries(platoon_study PRIVATE MPI::MPI_CXX)
  message(STATUS "platoon: MPI studies on (${MPIEXEC_EXECUTABLE})")
else()
  target_sources(platoon_study PRIVATE study/ranks_single.cpp)
  message(STATUS "platoon: MPI studies left out (PLATOON_WITH_MPI is OFF)")
endif()
# Debian's interpreter, which has python3-matplotlib (a pyenv python3 on PATH would not).
set(PLATOON_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with matplotlib, for the study's plots")
target_compile_definitions(platoon_study PRIVATE PLATOON_PYTHON="${PLATOON_PYTHON}")
# The plot script sits where the program finds it, beside the build's binary as beside an
# installed one: <bin>/../share/platoon (installed) or <bin>/share/platoon (build tree).
configure_file(study/plot_study.py ${CMAKE_BINARY_DIR}/share/platoon/plot_study.py COPYONLY)
configure_file(study/plot_dynamics.py ${CMAKE_BINARY_DIR}/share/platoon/plot_dynamics.py COPYONLY)
configure_file(study/plot_search.py ${CMAKE_BINARY_DIR}/share/platoon/plot_search.py COPYONLY)
configure_file(study/plot_hub.py ${CMAKE_BINARY_DIR}/share/platoon/plot_hub.py COPYONLY)
configure_file(study/plot_logit.py ${CMAKE_BINARY_DIR}/share/platoon/plot_logit.py COPYONLY)

add_library(platoon_cli_lib cli/commands.cpp cli/analyze.cpp cli/solver_flags.cpp cli/network.cpp)
target_link_libraries(platoon_cli_lib PUBLIC platoon_study platoon_network CLI11::CLI11)
if(TARGET platoon_family_markov)
  target_compile_definitions(platoon_cli_lib PRIVATE PLATOON_HAS_MARKOV=1)
endif()

add_executable(platoon cli/main.cpp)
target_link_libraries(platoon PRIVATE platoon_cli_lib)
include(GNUInstallDirs)
install(TARGETS platoon RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES study/plot_study.py study/plot_dynamics.py study/plot_search.py study/plot_hub.py study/plot_logit.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/platoon)

# The Python module `import platoon` (python/): on when pybind11 and Python's headers are
# found for the interpreter PLATOON_PYTHON (scripts/install-deps.sh installs them).
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE ${PLATOON_PYTHON})
find_package(pybind11 2.6 CONFIG QUIET)
option(PLATOON_WITH_PYTHON "Build the Python module (pybind11, NumPy)" ${pybind11_FOUND})
if(PLATOON_WITH_PYTHON)
  add_subdirectory(python)
else()
  message(STATUS "platoon: the Python module left out (PLATOON_WITH_PYTHON is OFF)")
endif()

if(PLATOON_FUZZ)
  add_executable(platoon_fuzz fuzz/fuzz_inputs.cpp)
  target_link_libraries(platoon_fuzz PRIVATE platoon_study platoon_network)
  target_link_options(platoon_fuzz PRIVATE -fsanitize=fuzzer)
  if(TARGET platoon_family_markov)
    target_compile_definitions(platoon_fuzz PRIVATE PLATOON_HAS_MARKOV=1)
  endif()
endif()
if(PLATOON_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PLATOON_BENCH)
  add_subdirectory(bench)
endif()
