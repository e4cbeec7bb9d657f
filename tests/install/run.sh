#!/usr/bin/env bash
# run.sh package|subdirectory SOURCE_DIR BUILD_DIR CXX
#   package:      cmake --install BUILD_DIR into a temporary prefix, build examples/cpp against it
#                 with find_package(kiln) alone, run it with no KILN_* variables from a directory
#                 outside both trees, and check the EXR and TIFF it wrote (the image module was
#                 found relative to the installed libkiln.so).
#   subdirectory: an outer project with add_subdirectory(SOURCE_DIR) configures, and <kiln/kiln.h>
#                 compiles with kiln::kiln's include directories (kiln itself is not built again).
set -euo pipefail
mode=$1 src=$(realpath "$2") build=$(realpath "$3") cxx=$4
tmp=$(mktemp -d "${TMPDIR:-/tmp}/kiln-install-test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
# No KILN_* variable may help the consumer find anything.
for v in $(env | sed -n 's/^\(KILN_[A-Za-z0-9_]*\)=.*/\1/p'); do unset "$v"; done

case $mode in
package)
  prefix=$tmp/prefix
  cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }
  for f in include/kiln/kiln.h include/kiln/version.h include/kiln/mesh/io.h include/kiln/bake/bake.h \
           lib/libkiln.so lib/kiln/libkiln_image_oiio.so lib/cmake/kiln/kilnConfig.cmake \
           lib/cmake/kiln/kilnConfigVersion.cmake lib/libkiln_mesh.a lib/libkiln_bake.a bin/kiln \
           $([ -d "$src/pipeline" ] && echo lib/libkiln_pipeline.a); do
    [ -e "$prefix/$f" ] || fail "not installed: $f"
  done
  # The package must not point back into the trees it came from.
  if grep -rlF -e "$src" -e "$build" "$prefix/lib/cmake" "$prefix/include"; then fail "installed files name the source or build tree"; fi

  cmake -S "$src/examples/cpp" -B "$tmp/example" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
        -DCMAKE_PREFIX_PATH="$prefix" >"$tmp/configure.log" || { cat "$tmp/configure.log"; fail "configure examples/cpp"; }
  cmake --build "$tmp/example" -j2 >"$tmp/build.log" || { cat "$tmp/build.log"; fail "build examples/cpp"; }
  libs=$(ldd "$tmp/example/bake_example")
  grep -qF "$prefix/lib/libkiln.so" <<<"$libs" || { echo "$libs"; fail "not linked to the installed libkiln.so"; }

  mkdir -p "$tmp/run" && cp "$src/tests/data/meshes/suzanne.obj" "$tmp/run/"
  cd "$tmp/run"
  LD_DEBUG=files "$tmp/example/bake_example" suzanne.obj maps >"$tmp/run.log" 2>"$tmp/ld.log" || { cat "$tmp/run.log"; grep -v '^ *[0-9]*:' "$tmp/ld.log" || true; fail "bake_example failed"; }
  for f in position.exr normal-object.png ao.png ao.tif; do
    [ -s "maps/$f" ] || fail "maps/$f missing or empty"
  done
  grep -q "file=$prefix/lib/kiln/libkiln_image_oiio.so" "$tmp/ld.log" || fail "the image module was not loaded from $prefix/lib/kiln"
  # The installed command line finds the same module from <prefix>/bin.
  LD_DEBUG=files "$prefix/bin/kiln" --quiet mip maps/position.exr maps/position-mip.exr --mips tiled 2>"$tmp/ld-cli.log" ||
    { grep -v '^ *[0-9]*:' "$tmp/ld-cli.log" || true; fail "installed kiln mip"; }
  [ -s maps/position-mip.exr ] || fail "installed kiln wrote no EXR"
  grep -q "file=$prefix/lib/kiln/libkiln_image_oiio.so" "$tmp/ld-cli.log" || fail "the installed kiln did not load $prefix/lib/kiln's module"
  # The installed Python module imports from the prefix alone and finds the image module beside it.
  pydir=$prefix/lib/python3/dist-packages
  if [ -d "$pydir/kiln" ]; then
    PYTHONPATH=$pydir /usr/bin/python3 - <<'PY' || fail "the installed Python module"
import numpy, kiln
kiln.write_image("py.exr", numpy.full((4, 8, 3), 0.25, numpy.float32))
back = kiln.read_image("py.exr")
assert back.shape == (4, 8, 3) and float(back.mean()) == 0.25, back.shape
assert kiln.__file__.startswith(__import__("os").environ["PYTHONPATH"]), kiln.__file__
PY
  fi
  echo "OK: installed package built, linked and ran: $(ls maps | tr '\n' ' ')"
  ;;
subdirectory)
  mkdir -p "$tmp/outer"
  modules=() && for m in mesh param raster bake pipeline; do [ -d "$src/$m" ] && modules+=("kiln::$m"); done
  cat >"$tmp/outer/CMakeLists.txt" <<CMAKE
cmake_minimum_required(VERSION 3.22)
project(outer LANGUAGES CXX)
add_subdirectory("$src" kiln)
foreach(t kiln::kiln ${modules[*]})
  if(NOT TARGET \${t})
    message(FATAL_ERROR "no target \${t}")
  endif()
endforeach()
if(TARGET mesh_tests OR TARGET regress)
  message(FATAL_ERROR "kiln's tests are configured inside another project")
endif()
# Links the umbrella and a static module (generation fails if their link interface names a
# target the outer project cannot see); not built here.
add_executable(app app.cpp)
target_link_libraries(app PRIVATE kiln::kiln)
add_executable(app_static app.cpp)
target_link_libraries(app_static PRIVATE ${modules[*]: -1})
# Built: the whole public API compiles with kiln::kiln's include directories.
add_library(headers OBJECT app.cpp)
target_include_directories(headers PRIVATE \$<TARGET_PROPERTY:kiln::kiln,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_features(headers PRIVATE cxx_std_20)
CMAKE
  cat >"$tmp/outer/app.cpp" <<'CPP'
#include <kiln/kiln.h>
static_assert(KILN_VERSION_MAJOR >= 0 && KILN_VERSION_MINOR >= 0 && KILN_VERSION_PATCH >= 0);
int main() { return kiln::version().empty(); }
CPP
  cmake -S "$tmp/outer" -B "$tmp/outer-build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
        >"$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "configure with add_subdirectory(kiln)"; }
  cmake --build "$tmp/outer-build" --target headers >"$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "<kiln/kiln.h> does not compile"; }
  echo "OK: add_subdirectory(kiln) configures; <kiln/kiln.h> compiles"
  ;;
*) fail "unknown mode $mode" ;;
esac
