# The Python module: its native part _platoon (pybind11) over the libraries the command
# uses, and the package platoon/ around it, laid out in <build>/python so that
# `PYTHONPATH=<build>/python /usr/bin/python3 -c "import platoon"` works after `make`.
find_package(pybind11 2.6 CONFIG REQUIRED)
# NO_EXTRAS: no link-time optimisation of the one binding file (the libraries it links are
# not LTO objects, so it gains nothing and only slows the link).
pybind11_add_module(_platoon NO_EXTRAS module.cpp)
target_link_libraries(_platoon PRIVATE platoon_cli_lib)
if(TARGET platoon_family_markov)
  target_compile_definitions(_platoon PRIVATE PLATOON_HAS_MARKOV=1)
endif()
set(PLATOON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/platoon)
set_target_properties(_platoon PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PLATOON_PACKAGE_DIR})
set(package_files __init__.py __init__.pyi _platoon.pyi py.typed)
foreach(file IN LISTS package_files)
  configure_file(platoon/${file} ${PLATOON_PACKAGE_DIR}/${file} COPYONLY)
endforeach()
# The plot scripts beside the module, where the study library looks beside "the program".
set(plot_scripts plot_study.py plot_dynamics.py plot_search.py plot_hub.py plot_logit.py)
foreach(script IN LISTS plot_scripts)
  configure_file(${PROJECT_SOURCE_DIR}/study/${script} ${PLATOON_PACKAGE_DIR}/share/platoon/${script} COPYONLY)
endforeach()

# Installed where Debian's python3 finds it: /usr/lib/python3/dist-packages under the
# prefix /usr, lib/python3.X/dist-packages under any other (/usr/local by default).
execute_process(COMMAND ${PLATOON_PYTHON} -c "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"
                OUTPUT_VARIABLE python_version OUTPUT_STRIP_TRAILING_WHITESPACE)
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_dir lib/python3/dist-packages)
else()
  set(default_dir lib/python${python_version}/dist-packages)
endif()
set(PLATOON_PYTHON_INSTALL_DIR ${default_dir} CACHE STRING "Where `make install` puts the package platoon (under the prefix)")
install(TARGETS _platoon LIBRARY DESTINATION ${PLATOON_PYTHON_INSTALL_DIR}/platoon)
list(TRANSFORM package_files PREPEND platoon/)
install(FILES ${package_files} DESTINATION ${PLATOON_PYTHON_INSTALL_DIR}/platoon)
list(TRANSFORM plot_scripts PREPEND ${PROJECT_SOURCE_DIR}/study/)
install(FILES ${plot_scripts} DESTINATION ${PLATOON_PYTHON_INSTALL_DIR}/platoon/share/platoon)
