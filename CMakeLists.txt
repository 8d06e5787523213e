cmake_minimum_required(VERSION 3.20)
project(ductile VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DUCTILE_NATIVE "Optimise Release builds for this CPU (-march=native)" ON)
option(DUCTILE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DUCTILE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DUCTILE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies the sanitizers)" OFF)
option(DUCTILE_PYTHON "Build the Python module if pybind11 is found (never in sanitizer builds)" ON)
set(DUCTILE_PYTHON_DIR "${CMAKE_BINARY_DIR}/python" CACHE PATH "Where the Python package is assembled")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(DUCTILE_NATIVE)
  string(APPEND CMAKE_CXX_FLAGS_RELEASE " -march=native")
  # GCC 12 predates Zen 4: -march=native there is znver3 plus AVX-512, and that combination
  # miscompiles (Stats.MeanAndIqmOfAHandComputedMatrix reads a wrong matrix at -O2 and above);
  # without AVX-512 it builds right, for about 10 % of `bench sim`
  # (docs/results/physics/bench_sim_material.txt)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    string(APPEND CMAKE_CXX_FLAGS_RELEASE " -mno-avx512f")
  endif()
endif()
# 1 where the Release flags hold -march=native: `ductile --version` and ductile._ductile say which,
# so that a comparison of the two can expect bit-for-bit results only from builds alike
set(DUCTILE_NATIVE_BUILD "$<IF:$<AND:$<BOOL:${DUCTILE_NATIVE}>,$<CONFIG:Release>>,1,0>")
add_compile_options(-Wall -Wextra -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-maybe-uninitialized)
endif()
# Eigen's matrix products take their packing buffers (up to 300 KiB each at the default network
# sizes) from the stack below this size, instead of from malloc at every product; at most two such
# buffers are live per thread (a thread's stack is 8 MiB by default)
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=524288)
if(DUCTILE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DUCTILE_FUZZ needs clang: cmake -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ ...")
  endif()
  set(DUCTILE_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(DUCTILE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(box2d REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 QUIET)
find_package(Threads REQUIRED)

# [SECTION] core: the wire, the task, files. No GL.
add_library(ductile_core STATIC
  core/model/material.cpp
  core/model/wire.cpp
  core/model/wire_contact.cpp
  core/model/banded.cpp
  core/model/contact.cpp
  core/model/box2d_chain.cpp
  core/task/curvature.cpp
  core/task/env.cpp
  core/task/goal.cpp
  core/task/goal_family.cpp
  core/task/baseline.cpp
  core/task/pendulum.cpp
  core/verify/verify.cpp
  core/verify/verify_contact.cpp
  core/util/config.cpp
  core/util/io.cpp
  core/util/stats.cpp)
target_include_directories(ductile_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ductile_core PUBLIC Eigen3::Eigen box2d::box2d nlohmann_json::nlohmann_json
  tomlplusplus::tomlplusplus)

# [SECTION] agents: the network core, replay, DDPG, TD3, SAC, checkpoints and the trainer
add_library(ductile_agents STATIC
  agents/nn.cpp
  agents/replay.cpp
  agents/her.cpp
  agents/normalizer.cpp
  agents/ddpg.cpp
  agents/td3.cpp
  agents/sac.cpp
  agents/registry.cpp
  agents/pair_runner.cpp
  agents/checkpoint.cpp
  agents/trainer.cpp)
target_link_libraries(ductile_agents PUBLIC ductile_core)

# [SECTION] render: draw lists, plots, the GL 3.3 backend, OSMesa and PNG
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb) # Debian's libstb holds the stb implementations
add_library(ductile_render STATIC
  render/font.cpp
  render/draw_list.cpp
  render/plot.cpp
  render/scene.cpp
  render/gl_backend.cpp
  render/offscreen.cpp)
target_link_libraries(ductile_render PUBLIC ductile_core PkgConfig::OSMESA PkgConfig::STB Threads::Threads)
target_compile_definitions(ductile_render PRIVATE DUCTILE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# sanitizer builds compile the libraries as unity sources (Eigen's templates once per four sources,
# not once per source); the one scripts/bootstrap.sh makes is portable, without FMA, so that joining
# sources cannot change a result there, where it could in a -march=native build (contraction after
# inlining across sources)
if(DUCTILE_SANITIZE)
  set_target_properties(ductile_core ductile_agents ductile_render PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
endif()

# [SECTION] the GUI: Dear ImGui and GLFW, drawn through the render backend
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
add_library(ductile_gui STATIC app/gui/gui.cpp)
target_include_directories(ductile_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ductile_gui PUBLIC ductile_agents ductile_render ductile_gui_script PkgConfig::IMGUI PkgConfig::GLFW ${CMAKE_DL_LIBS})

# [SECTION] the command line
add_executable(ductile
  app/cli/main.cpp
  app/cli/cli_common.cpp
  app/cli/process.cpp
  app/cli/slurm.cpp
  app/script.cpp
  app/cli/cmd_wire.cpp
  app/cli/cmd_task.cpp
  app/cli/cmd_bench.cpp
  app/cli/cmd_render.cpp
  app/cli/cmd_agents.cpp
  app/gui/cmd_gui.cpp)
target_link_libraries(ductile PRIVATE ductile_core ductile_agents ductile_render ductile_gui Threads::Threads)
target_compile_definitions(ductile PRIVATE "DUCTILE_NATIVE_BUILD=${DUCTILE_NATIVE_BUILD}")
# CLI11 2.1 is header-only: each source that includes it compiles all of it again, so the command
# line's sources compile as three unity sources
set_target_properties(ductile PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
if(TARGET CLI11::CLI11)
  target_link_libraries(ductile PRIVATE CLI11::CLI11)
endif()

# [SECTION] the Python module: ductile._ductile and the package around it, assembled in
# DUCTILE_PYTHON_DIR (PYTHONPATH=build/python, or `pip install --no-build-isolation .`)
if(DUCTILE_PYTHON AND NOT DUCTILE_SANITIZE)
  # Debian's interpreter by default: python3-numpy, python3-pytest and python3-torch are its packages
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
endif()
if(pybind11_FOUND)
  set_target_properties(ductile_core ductile_agents ductile_render PROPERTIES POSITION_INDEPENDENT_CODE ON)
  pybind11_add_module(_ductile python/src/module.cpp python/src/gym_env.cpp)
  set_source_files_properties(python/src/module.cpp PROPERTIES COMPILE_DEFINITIONS "DUCTILE_NATIVE_BUILD=${DUCTILE_NATIVE_BUILD}")
  target_include_directories(_ductile PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(_ductile PRIVATE ductile_agents ductile_render)
  set(pkg "${DUCTILE_PYTHON_DIR}/ductile")
  set_target_properties(_ductile PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${pkg}")
  file(GLOB DUCTILE_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/ductile/*.py)
  add_custom_target(ductile_python_files ALL
    COMMAND ${CMAKE_COMMAND} -E make_directory "${pkg}/data/tasks"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${DUCTILE_PY_SOURCES} "${pkg}/"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/paper.toml
      ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/goal_conditioned.toml ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/robust.toml
      ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/bent_start.toml ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/randomized.toml
      ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/noisy.toml ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/pins.toml
      ${CMAKE_CURRENT_SOURCE_DIR}/assets/tasks/goal_conditioned_pins.toml
      "${pkg}/data/tasks/"
    # the held-out goal sets (ductile.goal_set)
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/assets/goals/test "${pkg}/data/goals/test"
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/assets/goals/pins "${pkg}/data/goals/pins"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/assets/fonts/DejaVuSans.ttf "${pkg}/data/"
    COMMENT "assembling the Python package in ${pkg}")
  add_dependencies(_ductile ductile_python_files)
elseif(DUCTILE_PYTHON AND NOT DUCTILE_SANITIZE)
  message(STATUS "pybind11 (pybind11-dev) or python3-dev not found: the Python module is not built")
endif()

# [SECTION] fuzz targets: one per reader (tests/fuzz). With DUCTILE_FUZZ they are libFuzzer
# binaries (fuzz_NAME); in every test build, fuzz_replay_NAME runs the committed corpus once.
set(DUCTILE_FUZZ_TARGETS checkpoint goal config csv progress gui_script curvature set output_path)
add_library(ductile_gui_script STATIC app/gui/gui_script.cpp)
target_link_libraries(ductile_gui_script PUBLIC ductile_core)
target_include_directories(ductile_gui_script PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(DUCTILE_FUZZ)
  add_custom_target(fuzz_all)
  foreach(t ${DUCTILE_FUZZ_TARGETS})
    add_executable(fuzz_${t} tests/fuzz/fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE ductile_agents ductile_gui_script)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all fuzz_${t})
  endforeach()
endif()

# [SECTION] tests
if(DUCTILE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(core_tests
    tests/core/model/material_test.cpp
    tests/core/model/wire_test.cpp
    tests/core/model/box2d_chain_test.cpp
    tests/core/model/contact_test.cpp
    tests/core/model/self_contact_test.cpp
    tests/core/model/banded_test.cpp
    tests/core/task/curvature_test.cpp
    tests/core/task/env_test.cpp
    tests/core/task/goal_test.cpp
    tests/core/task/goal_family_test.cpp
    tests/core/task/baseline_test.cpp
    tests/core/task/instance_test.cpp
    tests/core/verify/verify_test.cpp
    tests/core/util/config_test.cpp
    tests/core/util/io_test.cpp
    tests/core/util/stats_test.cpp
    tests/core/util/rng_test.cpp)
  target_link_libraries(core_tests PRIVATE ductile_core GTest::gtest_main)
  target_compile_definitions(core_tests PRIVATE DUCTILE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_executable(render_tests
    tests/render/draw_list_test.cpp
    tests/render/plot_test.cpp
    tests/render/scene_test.cpp
    tests/render/offscreen_test.cpp)
  target_link_libraries(render_tests PRIVATE ductile_render GTest::gtest_main)
  target_compile_definitions(render_tests PRIVATE DUCTILE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_executable(agents_tests
    tests/agents/nn_test.cpp
    tests/agents/replay_test.cpp
    tests/agents/algorithms_test.cpp
    tests/agents/checkpoint_test.cpp
    tests/agents/trainer_test.cpp
    tests/agents/her_test.cpp
    tests/agents/normalizer_test.cpp
    tests/agents/pair_runner_test.cpp)
  target_link_libraries(agents_tests PRIVATE ductile_agents GTest::gtest_main)
  # (GoogleTest and Eigen compile once per unity source, not once per test file)
  set_target_properties(core_tests agents_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 4)
  target_compile_definitions(agents_tests PRIVATE DUCTILE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_executable(app_tests tests/app/gui/gui_test.cpp)
  target_link_libraries(app_tests PRIVATE ductile_gui GTest::gtest_main)
  target_compile_definitions(app_tests PRIVATE DUCTILE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  include(GoogleTest)
  gtest_discover_tests(app_tests DISCOVERY_TIMEOUT 60)
  # the out-of-distribution check (1,000 training goals simulated, about 70 s) is a test of its own
  # that starts early (COST below); the rest of core_tests is discovered
  gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-Instance.TheOodFamilyIsOutOfTheTrainingDistribution")
  add_test(NAME ood_family COMMAND core_tests --gtest_filter=Instance.TheOodFamilyIsOutOfTheTrainingDistribution)
  gtest_discover_tests(agents_tests DISCOVERY_TIMEOUT 60)
  gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60)
  # the update path compiled once more with Eigen's allocation check (tests/agents/alloc_check.hpp);
  # not in sanitizer builds, whose allocator replaces operator new itself
  if(NOT DUCTILE_SANITIZE)
  add_executable(agents_alloc_tests tests/agents/alloc_test.cpp agents/nn.cpp agents/replay.cpp agents/ddpg.cpp
    agents/td3.cpp agents/sac.cpp agents/registry.cpp agents/pair_runner.cpp)
  target_compile_options(agents_alloc_tests PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/tests/agents/alloc_check.hpp)
  target_include_directories(agents_alloc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(agents_alloc_tests PRIVATE ductile_core GTest::gtest_main Threads::Threads)
  gtest_discover_tests(agents_alloc_tests DISCOVERY_TIMEOUT 60)
  endif()
  if(TARGET _ductile)
    add_test(NAME python_tests COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
      ${CMAKE_CURRENT_SOURCE_DIR}/tests/python)
    set_tests_properties(python_tests PROPERTIES ENVIRONMENT
      "PYTHONPATH=${DUCTILE_PYTHON_DIR};DUCTILE_EXE=$<TARGET_FILE:ductile>;DUCTILE_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}")
  endif()
  foreach(t ${DUCTILE_FUZZ_TARGETS})
    add_executable(fuzz_replay_${t} tests/fuzz/fuzz_${t}.cpp tests/fuzz/replay_main.cpp)
    target_link_libraries(fuzz_replay_${t} PRIVATE ductile_agents ductile_gui_script)
    add_test(NAME fuzz_corpus_${t} COMMAND fuzz_replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz/corpus/${t})
  endforeach()
  add_test(NAME cli_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/app/cli/cli_test.sh $<TARGET_FILE:ductile>
    ${CMAKE_CURRENT_SOURCE_DIR})
  # the docs' command blocks run and their output compared (not in the sanitizer build: the outputs
  # and timings shown are an optimised build's); the checker fails a changed doc command; figures
  # name their files
  if(TARGET _ductile AND NOT DUCTILE_SANITIZE)
    set(doc_test ${CMAKE_CURRENT_SOURCE_DIR}/tests/docs/doc_test.py --build ${CMAKE_BINARY_DIR}
      --source ${CMAKE_CURRENT_SOURCE_DIR})
    add_test(NAME doc_test COMMAND ${Python_EXECUTABLE} ${doc_test})
    add_test(NAME doc_test_fails_a_changed_command COMMAND ${Python_EXECUTABLE} ${doc_test} --self-test)
    add_test(NAME doc_figures COMMAND ${Python_EXECUTABLE} ${doc_test} --figures)
    set_tests_properties(doc_test PROPERTIES COST 2000 ENVIRONMENT "DOC_TEST_PYTHON=${Python_EXECUTABLE}")
  endif()
  # no shell anywhere: no system() or popen() in the sources (a program runs through posix_spawnp)
  add_test(NAME no_shell COMMAND sh -c "! grep -rnE '(^|[^_a-zA-Z0-9.])(std::)?(system|popen)[[:space:]]*[(]' core app agents render python/src"
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # one output writer: no file opened for writing outside write_file_atomic but the known ones
  add_test(NAME one_writer COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tests/app/one_writer.sh ${CMAKE_CURRENT_SOURCE_DIR})
  # the longest tests start first (ctest runs in order of COST on a fresh build): last in line, the
  # command-line test ran alone on one core for 35 s (Release) and 146 s (sanitizers)
  set_tests_properties(cli_test PROPERTIES COST 1000)
  set_tests_properties(ood_family PROPERTIES COST 500)
  if(TARGET _ductile)
    set_tests_properties(python_tests PROPERTIES COST 100)
  endif()
endif()
