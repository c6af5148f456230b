add_executable(platoon_bench dynamics_bench.cpp)
find_package(benchmark REQUIRED)
target_link_libraries(platoon_bench PRIVATE platoon_solvers benchmark::benchmark)
