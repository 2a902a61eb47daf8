# Cross build for arm64 (AArch64: the ZCU104's Cortex-A53, docs/zcu104.md) with Debian's cross toolchain
# (crossbuild-essential-arm64) against arm64 -dev packages unpacked into a folder by scripts/arm64_root.sh.
#   cmake -S . -B build_arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake -DSGP_ARM64_ROOT=/path/to/root \
#         -DSGP_WITH_ROS=OFF
# The C library, libstdc++ and the dynamic loader are the toolchain's (/usr/aarch64-linux-gnu); everything else
# comes from the root (/usr/lib too: armadillo, hdf4 and ogdi, which gdal links, live there). Tests run under qemu-aarch64 (CMAKE_CROSSCOMPILING_EMULATOR), so ctest works as usual.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# Toolchain files are read again for every try_compile, where the cache is not: the environment carries it.
if(SGP_ARM64_ROOT)
  set(ENV{SGP_ARM64_ROOT} "${SGP_ARM64_ROOT}")
endif()
set(SGP_ARM64_ROOT "$ENV{SGP_ARM64_ROOT}" CACHE PATH "arm64 -dev packages unpacked by scripts/arm64_root.sh")
if(NOT SGP_ARM64_ROOT OR NOT EXISTS "${SGP_ARM64_ROOT}/usr/include")
  message(FATAL_ERROR "cmake/aarch64-linux-gnu.cmake: SGP_ARM64_ROOT='${SGP_ARM64_ROOT}' holds no unpacked arm64 "
    "packages (usr/include): run scripts/arm64_root.sh ROOT first, then pass -DSGP_ARM64_ROOT=ROOT")
endif()
set(SGP_ARM64_TOOLCHAIN_ROOT /usr/aarch64-linux-gnu)

# The build folder too: catkin finds its devel space there (paths already inside a root are not re-rooted).
set(CMAKE_FIND_ROOT_PATH "${SGP_ARM64_ROOT}" "${SGP_ARM64_TOOLCHAIN_ROOT}" "${CMAKE_BINARY_DIR}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The root's headers after the toolchain's (it holds no C library headers, but keeps them from shadowing), its
# libraries, and their own dependencies found at link time.
set(_sgp_libs "${SGP_ARM64_ROOT}/usr/lib/aarch64-linux-gnu")
set(_sgp_link "-L${_sgp_libs} -Wl,-rpath-link,${_sgp_libs}:${SGP_ARM64_ROOT}/lib/aarch64-linux-gnu:${SGP_ARM64_ROOT}/usr/lib")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_sgp_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_sgp_link}")
set(CMAKE_MODULE_LINKER_FLAGS_INIT "${_sgp_link}")
set(CMAKE_CXX_FLAGS_INIT "-idirafter ${SGP_ARM64_ROOT}/usr/include")
set(CMAKE_C_FLAGS_INIT "-idirafter ${SGP_ARM64_ROOT}/usr/include")

find_program(SGP_QEMU_AARCH64 qemu-aarch64)
if(SGP_QEMU_AARCH64)
  # The root holds links to the toolchain's C library and loader (arm64_root.sh): it is the guest's /.
  set(CMAKE_CROSSCOMPILING_EMULATOR "${SGP_QEMU_AARCH64};-L;${SGP_ARM64_ROOT}")
endif()
