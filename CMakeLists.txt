cmake_minimum_required(VERSION 3.16)
project(rebsim VERSION 0.1.0 LANGUAGES C
        DESCRIPTION "Hybrid rolling-element bearing vibration simulator and analyser")

include(CTest)
include(GNUInstallDirs)
include(CheckCCompilerFlag)

option(REB_WERROR "Treat warnings as errors" OFF)
option(REB_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(PkgConfig REQUIRED)
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
pkg_check_modules(CMOCKA IMPORTED_TARGET cmocka)

set(REB_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wstrict-prototypes
    -Wmissing-prototypes -Wvla)
if(REB_WERROR)
  list(APPEND REB_WARNINGS -Werror)
endif()
if(REB_SANITIZE)
  # gcc's -fsanitize=undefined leaves out float-cast-overflow ((size_t)NaN, (int)1e300): added, and
  # every finding stops the program (no recovery), so a test cannot pass over one.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

option(REB_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; ASan + UBSan; make fuzz)" OFF)
if(REB_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "REB_FUZZ needs clang (make fuzz configures CC=clang-14)")
  endif()
  # everything instrumented for coverage and checked; -fsanitize=fuzzer only on the fuzz programs
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined,float-cast-overflow -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

# POSIX interfaces (mkstemp, rename, fsync) are used in io/; declare them explicitly under C11.
add_compile_definitions(_POSIX_C_SOURCE=200809L)
# The version macros of include/rebsim/core.h must state the project's version.
file(STRINGS include/rebsim/core.h REB_CORE_H REGEX "#define REBSIM_VERSION_(MAJOR|MINOR|PATCH) ")
string(REGEX REPLACE ".*MAJOR ([0-9]+).*MINOR ([0-9]+).*PATCH ([0-9]+).*" "\\1.\\2.\\3" REB_HEADER_VERSION "${REB_CORE_H}")
if(NOT REB_HEADER_VERSION STREQUAL PROJECT_VERSION)
  message(FATAL_ERROR "include/rebsim/core.h states version ${REB_HEADER_VERSION}, the project ${PROJECT_VERSION}")
endif()

# --- library: sources grouped by the method's data flow (model/, analysis/, io/, plot/, core/)
file(GLOB REB_LIB_SOURCES CONFIGURE_DEPENDS
     src/core/*.c src/model/*.c src/analysis/*.c src/io/*.c src/plot/*.c)
# PLplot is not linked: src/plot/render.c loads it (dlopen of its soname) at the first figure, so
# that the commands without figures do not load its eleven shared libraries at every start.
find_program(REB_OBJDUMP objdump)
# reb_soname(VAR REGEX LIB...): the soname (objdump -p) of the first LIB matching REGEX, else "".
function(reb_soname var regex)
  set(so "")
  foreach(lib ${ARGN})
    if(NOT so AND REB_OBJDUMP AND lib MATCHES "${regex}")
      execute_process(COMMAND ${REB_OBJDUMP} -p ${lib} OUTPUT_VARIABLE dump ERROR_QUIET)
      if(dump MATCHES "SONAME +([^ \n\r]+)")
        set(so "${CMAKE_MATCH_1}")
      endif()
    endif()
  endforeach()
  set(${var} "${so}" PARENT_SCOPE)
endfunction()
reb_soname(REB_PLPLOT_SONAME "plplot" ${PLPLOT_LINK_LIBRARIES})
if(NOT REB_PLPLOT_SONAME)
  message(FATAL_ERROR "cannot find PLplot's soname (objdump -p on ${PLPLOT_LINK_LIBRARIES})")
endif()
message(STATUS "PLplot loaded at the first figure: ${REB_PLPLOT_SONAME}")
add_library(reb_plplot_headers INTERFACE)
target_include_directories(reb_plplot_headers INTERFACE ${PLPLOT_INCLUDE_DIRS})
target_compile_definitions(reb_plplot_headers INTERFACE REB_PLPLOT_SONAME="${REB_PLPLOT_SONAME}")
set(REB_DEPS PkgConfig::FFTW3 PkgConfig::SNDFILE PkgConfig::GSL PkgConfig::MATIO
    PkgConfig::JANSSON PkgConfig::SAMPLERATE Threads::Threads ${CMAKE_DL_LIBS} m)

add_library(rebsim_obj OBJECT ${REB_LIB_SOURCES})
target_include_directories(rebsim_obj PUBLIC ${CMAKE_SOURCE_DIR}/include PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_options(rebsim_obj PRIVATE ${REB_WARNINGS})
# The library's loops at -O3 in optimised builds (the vectoriser's full cost model: the spectra's
# read-outs, the envelope's magnitude, the resampling) and math functions without errno (sqrt
# inlined and vectorised; nothing here reads errno after a math call): the same IEEE operations in
# the same order, so the same bits (a 60 s `rebsim analyze`: results.h5 byte-identical), and some
# 5 % less CPU for the whole process (bench_analyze.sh).
target_compile_options(rebsim_obj PRIVATE -fno-math-errno $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
# the shared library exports reb_* for callers, not for interposition: calls between its own
# functions may then be direct and inlined (as in the static library; 30 % of the generation time
# through Python went to PLT calls without it)
check_c_compiler_flag(-fno-semantic-interposition REB_HAVE_NO_SEM_INTERPOSITION)
if(REB_HAVE_NO_SEM_INTERPOSITION)
  target_compile_options(rebsim_obj PRIVATE -fno-semantic-interposition)
endif()
target_link_libraries(rebsim_obj PUBLIC ${REB_DEPS} PRIVATE reb_plplot_headers)

add_library(rebsim SHARED $<TARGET_OBJECTS:rebsim_obj>)
add_library(rebsim_static STATIC $<TARGET_OBJECTS:rebsim_obj>)
set_target_properties(rebsim PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                      LINK_DEPENDS ${CMAKE_SOURCE_DIR}/rebsim.map)
# the shared library exports the public API only (reb_*), not the private reb__* helpers
target_link_options(rebsim PRIVATE "LINKER:--version-script=${CMAKE_SOURCE_DIR}/rebsim.map")
set_target_properties(rebsim_static PROPERTIES OUTPUT_NAME rebsim)
foreach(t rebsim rebsim_static)
  target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${t} PUBLIC ${REB_DEPS})
endforeach()

# --- the rebsim program (only cli/ parses arguments and prints)
file(GLOB REB_CLI_SOURCES CONFIGURE_DEPENDS cli/*.c)
add_executable(rebsim_cli ${REB_CLI_SOURCES})
set_target_properties(rebsim_cli PROPERTIES OUTPUT_NAME rebsim)
target_include_directories(rebsim_cli PRIVATE ${CMAKE_SOURCE_DIR}/cli)
target_compile_options(rebsim_cli PRIVATE ${REB_WARNINGS})

# --- dataset module (owner: helper "dataset"): src/dataset/*.c, HDF5 (required), MPI (optional).
#     HDF5 is used from one thread only, so the serial library is enough. MPI only touches the CLI
#     (rank/size/reduce around `rebsim dataset`); it is enabled when Open MPI's C bindings exist.
# The evaluation (src/evaluate/) runs on the dataset engine.
file(GLOB REB_DATASET_SOURCES CONFIGURE_DEPENDS src/dataset/*.c src/evaluate/*.c)
target_sources(rebsim_obj PRIVATE ${REB_DATASET_SOURCES})
pkg_check_modules(HDF5 IMPORTED_TARGET hdf5)
if(HDF5_FOUND)
  set(REB_HDF5_TARGET PkgConfig::HDF5)
else()
  find_package(HDF5 REQUIRED COMPONENTS C)
  add_library(reb_hdf5 INTERFACE)
  target_include_directories(reb_hdf5 INTERFACE ${HDF5_C_INCLUDE_DIRS})
  target_link_libraries(reb_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
  set(REB_HDF5_TARGET reb_hdf5)
endif()
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)  # workers pre-compress HDF5 chunks
foreach(t rebsim_obj rebsim rebsim_static)
  target_link_libraries(${t} PUBLIC ${REB_HDF5_TARGET} PkgConfig::ZLIB)
endforeach()
find_package(MPI COMPONENTS C QUIET)
set(REB_MPI_DEFAULT OFF)
if(MPI_C_FOUND)
  set(REB_MPI_DEFAULT ON)
endif()
option(REB_MPI "Build 'rebsim dataset' with MPI (Open MPI) support" ${REB_MPI_DEFAULT})
if(REB_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  target_compile_definitions(rebsim_cli PRIVATE REB_HAVE_MPI=1)
  # Open MPI is loaded by cmd_dataset.c under a launcher only (dlopen of its soname): linked, its
  # seven shared libraries were loaded at every start of every command. Another MPI is linked.
  set(REB_MPI_SONAME "")
  include(CheckSymbolExists)
  set(CMAKE_REQUIRED_INCLUDES ${MPI_C_INCLUDE_DIRS})
  check_symbol_exists(OMPI_MAJOR_VERSION mpi.h REB_HAVE_OPEN_MPI)
  unset(CMAKE_REQUIRED_INCLUDES)
  if(REB_HAVE_OPEN_MPI)
    reb_soname(REB_MPI_SONAME "libmpi\\.so" ${MPI_C_LIBRARIES})
  endif()
  if(REB_MPI_SONAME)
    message(STATUS "Open MPI loaded under a launcher: ${REB_MPI_SONAME}")
    target_include_directories(rebsim_cli PRIVATE ${MPI_C_INCLUDE_DIRS})
    target_compile_definitions(rebsim_cli PRIVATE REB_MPI_SONAME="${REB_MPI_SONAME}")
  else()
    target_link_libraries(rebsim_cli PRIVATE MPI::MPI_C)
  endif()
endif()
# --- end of the dataset block

# --- the program's start-up: HDF5 and libmatio linked statically into `rebsim` where Debian ships
# their archives (libhdf5-dev, libmatio-dev). Debian's shared libhdf5 needs libcurl (for its S3
# driver, which rebsim never uses) and with it some 30 more shared libraries (TLS, Kerberos,
# LDAP, ...) that every run of the program loaded and relocated: `rebsim --version` took 39 ms,
# 18 ms with the archives (perf stat -r 20), a gain for every command a user or a script runs. The
# archives bring only the objects rebsim calls. The installed libraries (librebsim.so/.a) keep
# the shared HDF5 and libmatio, so that a process with h5py or another HDF5 user has one HDF5.
option(REB_CLI_STATIC_HDF5 "Link HDF5 and libmatio statically into the rebsim program" ON)
if(REB_CLI_STATIC_HDF5)
  find_library(REB_MATIO_ARCHIVE NAMES libmatio.a HINTS ${MATIO_LIBRARY_DIRS})
  find_library(REB_HDF5_ARCHIVE NAMES libhdf5.a HINTS ${HDF5_LIBRARY_DIRS}
               PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/hdf5/serial NO_DEFAULT_PATH)
  find_library(REB_SZ_LIB NAMES sz)
  find_library(REB_AEC_LIB NAMES aec)
  if(REB_MATIO_ARCHIVE AND REB_HDF5_ARCHIVE AND REB_SZ_LIB AND REB_AEC_LIB)
    message(STATUS "rebsim program: HDF5 and libmatio linked statically (${REB_HDF5_ARCHIVE})")
    add_library(rebsim_cli_lib STATIC $<TARGET_OBJECTS:rebsim_obj>)
    set_target_properties(rebsim_cli_lib PROPERTIES OUTPUT_NAME rebsim_cli)
    target_include_directories(rebsim_cli_lib PUBLIC ${CMAKE_SOURCE_DIR}/include)
    set(REB_CLI_DEPS ${REB_DEPS})
    list(REMOVE_ITEM REB_CLI_DEPS PkgConfig::MATIO)
    # libmatio before HDF5 (it calls HDF5 for v7.3 files), HDF5 before its own dependencies
    target_link_libraries(rebsim_cli_lib PUBLIC ${REB_CLI_DEPS} ${REB_MATIO_ARCHIVE} ${REB_HDF5_ARCHIVE}
                          ${REB_SZ_LIB} ${REB_AEC_LIB} PkgConfig::ZLIB ${CMAKE_DL_LIBS} Threads::Threads m)
    target_link_libraries(rebsim_cli PRIVATE rebsim_cli_lib)
  else()
    target_link_libraries(rebsim_cli PRIVATE rebsim_static)
  endif()
else()
  target_link_libraries(rebsim_cli PRIVATE rebsim_static)
endif()

# --- tests: one executable and one ctest entry per tests/test_<module>.c
if(BUILD_TESTING)
  if(NOT CMOCKA_FOUND)
    message(FATAL_ERROR "cmocka not found: install libcmocka-dev (make deps does)")
  endif()
  get_filename_component(REB_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" ABSOLUTE)
  file(GLOB REB_TESTS CONFIGURE_DEPENDS tests/test_*.c)
  file(GLOB REB_TEST_HELPERS CONFIGURE_DEPENDS tests/support/*.c)
  foreach(src ${REB_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} ${REB_TEST_HELPERS})
    target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
    target_compile_options(${name} PRIVATE ${REB_WARNINGS})
    target_link_libraries(${name} PRIVATE rebsim_static PkgConfig::CMOCKA)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES
      ENVIRONMENT "REB_DATA_DIR=${REB_DATA_DIR};REB_CLI=$<TARGET_FILE:rebsim_cli>;REB_TMP=${CMAKE_BINARY_DIR}/testtmp;REB_SRC=${CMAKE_SOURCE_DIR}"
      SKIP_RETURN_CODE 77)
  endforeach()
  # Command-line tests: shell scripts driving the real program (exit codes, messages, no partial files)
  file(GLOB REB_CLI_TESTS CONFIGURE_DEPENDS tests/cli_*.sh)
  foreach(src ${REB_CLI_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME ${name} COMMAND sh ${src} $<TARGET_FILE:rebsim_cli>)
    set_tests_properties(${name} PROPERTIES
      ENVIRONMENT "REB_DATA_DIR=${REB_DATA_DIR};REB_TMP=${CMAKE_BINARY_DIR}/testtmp" SKIP_RETURN_CODE 77)
  endforeach()
endif()

# --- Python package: python/rebsim over the shared library (ctypes), tested with pytest through the
#     same build's librebsim and rebsim program. Debian's /usr/bin/python3 has python3-numpy and the
#     other modules (scripts/install-deps.sh); a python3 found first on PATH (pyenv, conda) may not,
#     so it is used only when /usr/bin/python3 does not exist. The sanitizer build loads its
#     instrumented library into Python with the compiler's ASan runtime preloaded.
if(BUILD_TESTING)
  if(EXISTS /usr/bin/python3)
    set(REB_PYTHON_DEFAULT /usr/bin/python3)
  else()
    find_program(REB_PYTHON_DEFAULT NAMES python3)
  endif()
  set(REB_PYTHON "${REB_PYTHON_DEFAULT}" CACHE FILEPATH "Python interpreter (with numpy) of the Python tests")
  set(REB_PY_ENV "REBSIM_LIBRARY=$<TARGET_FILE:rebsim>;REB_CLI=$<TARGET_FILE:rebsim_cli>;REB_DATA_DIR=${REB_DATA_DIR}"
      "REB_TMP=${CMAKE_BINARY_DIR}/testtmp;PYTHONPATH=${CMAKE_SOURCE_DIR}/python;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  if(REB_SANITIZE)
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE REB_LIBASAN
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    # Python's own allocations are not ours: leak checking off, every other finding stops the test
    list(APPEND REB_PY_ENV "LD_PRELOAD=${REB_LIBASAN}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1"
         "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1" "REB_SANITIZE=1")
  endif()
  if(REB_PYTHON)
    add_test(NAME python COMMAND ${REB_PYTHON} ${CMAKE_SOURCE_DIR}/python/tests/run.py -q)
  else()
    add_test(NAME python COMMAND sh -c "echo 'skipped: no python3 found'; exit 77")
  endif()
  set_tests_properties(python PROPERTIES ENVIRONMENT "${REB_PY_ENV}" SKIP_RETURN_CODE 77 TIMEOUT 1800)
endif()

# --- fuzz targets (fuzz/targets.c): the regression replay in every build (tests/fuzz/<target>/ are
#     inputs that once crashed or hung a target), the libFuzzer programs with REB_FUZZ (make fuzz)
set(REB_FUZZ_TARGETS audio raw text speed mat npy spec meta)
set(REB_FUZZ_COMMON fuzz/targets.c)
add_executable(fuzz_replay fuzz/replay.c ${REB_FUZZ_COMMON})
target_include_directories(fuzz_replay PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/cli)
target_compile_options(fuzz_replay PRIVATE ${REB_WARNINGS})
target_link_libraries(fuzz_replay PRIVATE rebsim_static)
if(BUILD_TESTING)
  add_test(NAME fuzz_regression COMMAND fuzz_replay --all ${CMAKE_SOURCE_DIR}/tests/fuzz)
  set_tests_properties(fuzz_regression PROPERTIES ENVIRONMENT "TMPDIR=${CMAKE_BINARY_DIR}/testtmp")
endif()
if(REB_FUZZ)
  add_custom_target(fuzzers)
  foreach(t ${REB_FUZZ_TARGETS})
    add_executable(fuzz_${t} fuzz/libfuzzer.c ${REB_FUZZ_COMMON})
    target_include_directories(fuzz_${t} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/cli)
    target_compile_options(fuzz_${t} PRIVATE ${REB_WARNINGS})
    target_compile_definitions(fuzz_${t} PRIVATE REB_FUZZ_TARGET=${t})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(fuzz_${t} PRIVATE rebsim_static)
    add_dependencies(fuzzers fuzz_${t})
  endforeach()
endif()

# --- examples: short programs using the public API; always built
file(GLOB REB_EXAMPLES CONFIGURE_DEPENDS examples/*.c)
foreach(src ${REB_EXAMPLES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(example_${name} ${src})
  target_compile_options(example_${name} PRIVATE ${REB_WARNINGS})
  target_link_libraries(example_${name} PRIVATE rebsim_static)
endforeach()

# --- benchmarks: built on demand (make bench), never part of the test run
file(GLOB REB_BENCH CONFIGURE_DEPENDS bench/bench_*.c)
add_custom_target(benchmarks)
foreach(src ${REB_BENCH})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} EXCLUDE_FROM_ALL ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${REB_WARNINGS})
  target_link_libraries(${name} PRIVATE rebsim_static)
  add_dependencies(benchmarks ${name})
endforeach()

# --- install: headers, libraries, program, pkg-config file
install(DIRECTORY include/rebsim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS rebsim rebsim_static LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS rebsim_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# rebsim.pc is relocatable: its prefix is found from the file's own place (${pcfiledir}), so that
# `cmake --install build --prefix DIR` works with a prefix chosen at install time, not configure time.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(REB_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  set(REB_PC_LIBDIR "${CMAKE_INSTALL_FULL_LIBDIR}")
  set(REB_PC_INCLUDEDIR "${CMAKE_INSTALL_FULL_INCLUDEDIR}")
else()
  file(RELATIVE_PATH REB_PC_UP "/reb/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/reb")
  string(REGEX REPLACE "/$" "" REB_PC_UP "${REB_PC_UP}")
  set(REB_PC_PREFIX "\${pcfiledir}/${REB_PC_UP}")
  set(REB_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
  set(REB_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(rebsim.pc.in rebsim.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/rebsim.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
