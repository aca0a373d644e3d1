# Sourced by scripts/test and scripts/demo: makes sure the Debian packages the build needs are
# present, installing them with apt-get when run as root, or printing the exact command and
# stopping when not. Ends with one clear line on failure, never a CMake backtrace.

# Debian package -> a file it installs (how we tell it is present without dpkg on other systems).
offroad_required_packages() {
  cat <<'LIST'
cmake /usr/bin/cmake
ninja-build /usr/bin/ninja
g++ /usr/bin/g++
libeigen3-dev /usr/include/eigen3/Eigen/Core
libgtest-dev /usr/include/gtest/gtest.h
libbenchmark-dev /usr/include/benchmark/benchmark.h
libboost-graph-dev /usr/include/boost/graph/astar_search.hpp
pkg-config /usr/bin/pkg-config
libcairo2-dev /usr/include/cairo/cairo.h
fonts-dejavu-core /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
LIST
}

offroad_ensure_packages() {
  local extra=("$@") missing=() pkg file
  while read -r pkg file; do
    [ -e "$file" ] || missing+=("$pkg")
  done < <(offroad_required_packages)
  for pkg in "${extra[@]}"; do
    case "$pkg" in
      clang) command -v clang++ >/dev/null 2>&1 || missing+=(clang) ;;
      clang-format) command -v clang-format >/dev/null 2>&1 || missing+=(clang-format) ;;
      libclang-rt-dev) compgen -G "/usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.asan*" >/dev/null || missing+=(libclang-rt-dev) ;;
      pybind11-dev) [ -e /usr/include/pybind11/pybind11.h ] || missing+=(pybind11-dev) ;;
      python3-dev) compgen -G "/usr/include/python3*/Python.h" >/dev/null || missing+=(python3-dev) ;;
      # Debian's interpreter, which apt's python3-* packages serve (a python3 earlier on PATH,
      # e.g. pyenv's, does not see them): the Python module is built and tested for this one.
      python3-numpy | python3-pytest | python3-matplotlib)
        /usr/bin/python3 -c "import ${pkg#python3-}" >/dev/null 2>&1 || missing+=("$pkg") ;;
      *) missing+=("$pkg") ;;
    esac
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "offroad: installing missing packages: ${missing[*]}"
    if ! { DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
           DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >/tmp/offroad-apt.log 2>&1; then
      echo "offroad: apt-get could not install ${missing[*]} (log: /tmp/offroad-apt.log)" >&2
      return 1
    fi
    return 0
  fi
  echo "offroad: missing packages; run: sudo apt-get install ${missing[*]}" >&2
  return 1
}

# Picks Ninja when present (it is on the package list above), so builds use both cores well.
offroad_generator_args() {
  if command -v ninja >/dev/null 2>&1; then echo "-G Ninja"; fi
}

# The Python module's packages (scripts/test builds and tests it; OFFROAD_PYTHON=OFF skips it).
offroad_python_packages() {
  echo pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
}

offroad_jobs() {
  nproc 2>/dev/null || echo 2
}
