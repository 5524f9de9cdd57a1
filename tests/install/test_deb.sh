#!/usr/bin/env bash
# Builds the .deb with CPack, checks its control fields (every shared library its binaries need
# from outside the package comes from a package named in Depends), unpacks it into an empty
# folder (`dpkg-deb -x`, no root) and runs `vgrade --version` and, when the Python module is
# built, `import vgrade` from there. CTest runs it (label install).
#
#   test_deb.sh CPACK BUILD_DIR WORK_DIR VERSION PYTHON_MODULE(ON|OFF) [PYTHON]
set -euo pipefail
cpack=$1 build=$2 work=$3 version=$4 python_module=$5 python=${6:-/usr/bin/python3}
fail() { echo "test_deb: FAIL: $*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
"$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$work/package" > "$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log"; fail "cpack"; }
debs=("$work"/package/vgrade_*.deb)
[[ ${#debs[@]} == 1 && -f "${debs[0]}" ]] || fail "expected one vgrade_*.deb in $work/package"
deb=${debs[0]}
echo "test_deb: $(basename "$deb"), $(stat -c %s "$deb") bytes"
dpkg-deb -I "$deb"

[[ "$(dpkg-deb -f "$deb" Package)" == vgrade ]] || fail "Package is not vgrade"
[[ "$(dpkg-deb -f "$deb" Version)" == "$version" ]] || fail "Version is not $version"
[[ -n "$(dpkg-deb -f "$deb" Maintainer)" ]] || fail "no Maintainer"
depends=$(dpkg-deb -f "$deb" Depends)
[[ -n "$depends" ]] || fail "no Depends"
# Package names in Depends, one per line (alternatives and versions dropped).
depends_names=$(tr ',|' '\n\n' <<< "$depends" | sed 's/(.*)//; s/[[:space:]]//g' | sort -u)

root="$work/root"
dpkg-deb -x "$deb" "$root"
unset LD_LIBRARY_PATH

# Every ELF file of the package: each library it links directly (NEEDED) is either in the
# package or comes from a package that Depends names.
mapfile -t elves < <(find "$root" -type f \( -name '*.so*' -o -path '*/bin/*' \) \
                       -exec sh -c 'head -c 4 "$1" | grep -q ELF' _ {} \; -print)
[[ ${#elves[@]} -ge 8 ]] || fail "expected vgrade and 7 libraries, found ${#elves[@]} ELF files"
declare -A needed_from   # soname -> the file that links it (for messages)
declare -A candidate_of  # a path dpkg may know the library by -> soname
for elf in "${elves[@]}"; do
  # ldd: "soname => path (address)", or "path (address)" for the dynamic loader.
  resolved=$(ldd "$elf" | awk '$2 == "=>" {print $1, $3}
                               $1 ~ /^\// {n = split($1, p, "/"); print p[n], $1}')
  for soname in $(readelf -d "$elf" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    path=$(awk -v n="$soname" '$1 == n {print $2}' <<< "$resolved")
    [[ -n "$path" && "$path" != "not" ]] || fail "$elf: $soname not found"
    [[ "$path" == "$root"/* ]] && continue
    needed_from[$soname]=$(basename "$elf")
    # With merged /usr a file may be registered under /lib or /usr/lib.
    for candidate in "$path" "$(readlink -f "$path")" "${path#/usr}" "/usr${path}"; do
      candidate_of[$candidate]=$soname
    done
  done
done
[[ ${#needed_from[@]} -gt 0 ]] || fail "no library from outside the package: the check saw nothing"
declare -A owner_of
while IFS= read -r line; do  # "package:arch: /path"
  path=${line#*: }
  [[ -n "${candidate_of[$path]:-}" ]] && owner_of[${candidate_of[$path]}]=${line%%:*}
done < <(dpkg -S "${!candidate_of[@]}" 2>/dev/null || true)
for soname in "${!needed_from[@]}"; do
  owner=${owner_of[$soname]:-}
  [[ -n "$owner" ]] || fail "${needed_from[$soname]}: no Debian package owns $soname"
  grep -qx "$owner" <<< "$depends_names" ||
    fail "${needed_from[$soname]} needs $soname from $owner, which Depends does not name: $depends"
done
echo "test_deb: ${#needed_from[@]} libraries from outside the package, each from a package in Depends"
grep -qx fonts-dejavu-core <<< "$depends_names" ||
  fail "Depends lacks fonts-dejavu-core, the font of the pictures: $depends"

# Runs from the unpacked tree; its own libraries come from there (RPATH).
vgrade="$root/usr/bin/vgrade"
out=$("$vgrade" --version)
[[ "$out" == "vgrade $version" ]] || fail "vgrade --version printed '$out'"
core_lib=$(ldd "$vgrade" | awk '/libvgrade_core/ {print $3}')
[[ "$core_lib" == "$root"/* ]] || fail "unpacked vgrade loads libvgrade_core from '$core_lib'"
[[ -f "$root/usr/share/man/man1/vgrade.1" ]] || fail "no man page"
# The OpenVDB module, beside the libraries (vgrade_fields loads it from there).
fields_lib=$(find "$root" -name 'libvgrade_fields.so.*' -type f | head -n1)
[[ -f "$(dirname "$fields_lib")/libvgrade_vdb.so" ]] || fail "no libvgrade_vdb.so beside $fields_lib"
io_lib=$(find "$root" -name 'libvgrade_io.so.*' -type f | head -n1)
[[ -f "$(dirname "$io_lib")/libvgrade_3mf.so" ]] || fail "no libvgrade_3mf.so beside $io_lib"
[[ -f "$(dirname "$io_lib")/libvgrade_exr.so" ]] || fail "no libvgrade_exr.so beside $io_lib"
[[ -f "$(dirname "$io_lib")/libvgrade_ply.so" ]] || fail "no libvgrade_ply.so beside $io_lib"
repair_lib=$(find "$root" -name 'libvgrade_repair.so.*' -type f | head -n1)
[[ -f "$(dirname "$repair_lib")/libvgrade_cgal.so" ]] || fail "no libvgrade_cgal.so beside $repair_lib"
[[ -n "$(find "$root" -name vgradeConfig.cmake)" ]] || fail "no vgradeConfig.cmake"

if [[ "$python_module" == ON ]]; then
  grep -qx python3 <<< "$depends_names" || fail "the Python module is packaged; Depends lacks python3"
  site="$root/usr/lib/python3/dist-packages"
  module=$(PYTHONPATH="$site" PYTHONNOUSERSITE=1 "$python" -c 'import vgrade; print(vgrade.__file__)')
  [[ "$module" == "$site"/* ]] || fail "import vgrade loaded '$module', not the package's"
  echo "test_deb: import vgrade: $module"
fi
echo "test_deb: OK"
