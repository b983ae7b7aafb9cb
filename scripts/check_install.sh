#!/usr/bin/env bash
# Checks an install of a built tree the way a host project sees it (docs/embedding.md):
#   scripts/check_install.sh [BUILD_DIR]          (default: build)
# installs BUILD_DIR into a temporary prefix, checks the installed tree (real files, the
# package files, no build-only flags exported, the command runs), compiles every installed
# header on its own, then configures, builds and runs examples/embed against the prefix
# with find_package(mrfluid). Exits non-zero on the first failure; removes its temporaries.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

build=${1:-build}
work=$(mktemp -d "${TMPDIR:-/tmp}/mrfluid-install.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

fail() { echo "check_install.sh: FAILED: $*" >&2; exit 1; }

echo "check_install.sh: installing $build into $prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"

# The build tree links the module folders; an install must hold copies.
links=$(find "$prefix" -type l)
[[ -z "$links" ]] || fail "symbolic links in the installed tree: $links"
for f in include/mrfluid/mrfluid.hpp include/mrfluid/version.hpp bin/mrfluid \
         lib/cmake/mrfluid/mrfluidConfig.cmake lib/cmake/mrfluid/mrfluidConfigVersion.cmake \
         lib/cmake/mrfluid/mrfluidTargets.cmake; do
  [[ -f "$prefix/$f" ]] || fail "$f not installed"
done
for m in fmm engine bem dynamics io; do
  [[ -n $(find "$prefix/include/mrfluid/$m" -name '*.hpp') ]] || fail "no headers of $m"
done
[[ ! -e "$prefix/include/mrfluid/io/detail" ]] || fail "detail/ headers installed"
# Warnings and sanitizers are mrfluid's own business, and nothing may point into the build.
if grep -nE 'mrfluid_settings|-fsanitize|-Wall|'"$(realpath "$build")" \
     "$prefix"/lib/cmake/mrfluid/mrfluidTargets*.cmake; then
  fail "the exported targets carry build-only settings"
fi
"$prefix/bin/mrfluid" --version | grep -q . || fail "the installed mrfluid command does not run"

echo "check_install.sh: compiling each installed header alone"
cxx=${CXX:-c++}
export cxx prefix
(cd "$prefix/include" && find mrfluid -name '*.hpp' | sort) |
  xargs -P "$(nproc)" -I{} sh -c \
    'echo "#include <{}>" | "$cxx" -std=c++20 -fsyntax-only -I"$prefix/include" -x c++ - ||
     { echo "check_install.sh: FAILED: <{}> does not compile on its own" >&2; exit 255; }'

echo "check_install.sh: building examples/embed against the install"
cmake -S examples/embed -B "$work/embed" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" > "$work/embed-configure.log" ||
  { cat "$work/embed-configure.log"; fail "examples/embed does not configure"; }
cmake --build "$work/embed" || fail "examples/embed does not build"
"$work/embed/embed" || fail "examples/embed did not exit 0"
echo "check_install.sh: install, headers and examples/embed passed"
