add_executable(platoon_bench dynamics_bench.cpp search_bench.cpp network_bench.cpp)
find_package(benchmark REQUIRED)
target_link_libraries(platoon_bench PRIVATE platoon_study platoon_network benchmark::benchmark)
# The Markov chain benchmarks need the family built (PLATOON_WITH_SUITESPARSE).
if(TARGET platoon_family_markov)
  target_sources(platoon_bench PRIVATE markov_bench.cpp)
endif()
# The logit solver's benchmarks need its family.
if(TARGET platoon_family_logit)
  target_sources(platoon_bench PRIVATE logit_bench.cpp)
endif()
# The fleet game's benchmarks need its family (which needs the markov one).
if(TARGET platoon_family_fleet)
  target_sources(platoon_bench PRIVATE fleet_bench.cpp)
endif()
