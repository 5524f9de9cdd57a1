#!/usr/bin/env bash
# `cmake --install` into an empty prefix, then a project outside the tree (tests/install/consumer)
# configures against it with find_package(vgrade CONFIG), builds and runs; what it computes
# through the libraries must agree with the installed `vgrade` on the same files. Also checks
# the installed layout, RPATHs and the man page. CTest runs it (label install).
#
#   test_install.sh CMAKE BUILD_DIR WORK_DIR SOURCE_DIR CXX_COMPILER BUILD_TYPE [LAUNCHER]
set -euo pipefail
cmake=$1 build=$2 work=$3 source=$4 cxx=$5 build_type=$6 launcher=${7:-}
prefix="$work/prefix"
fail() { echo "test_install: FAIL: $*" >&2; exit 1; }

rm -rf "$work"
mkdir -p "$work"
"$cmake" --install "$build" --prefix "$prefix" > "$work/install.log"

# Layout.
for f in bin/vgrade include/vgrade/core/mesh.hpp include/vgrade/pipeline/job_runner.hpp \
         share/man/man1/vgrade.1; do
  [[ -e "$prefix/$f" ]] || fail "not installed: $f"
done
config=$(find "$prefix" -name vgradeConfig.cmake)
[[ -n "$config" ]] || fail "no vgradeConfig.cmake under $prefix"
for private in fields/field_set_impl.hpp fields/vdb_module.hpp engine/polygon_ops.hpp \
               engine/grading_pieces.hpp; do
  [[ ! -e "$prefix/include/vgrade/$private" ]] || fail "private header installed: $private"
done

# The installed CLI loads the installed libraries (RPATH), not the build tree's.
unset LD_LIBRARY_PATH
vgrade="$prefix/bin/vgrade"
core_lib=$(ldd "$vgrade" | awk '/libvgrade_core/ {print $3}')
[[ "$core_lib" == "$prefix"/* ]] || fail "installed vgrade loads libvgrade_core from '$core_lib'"

# The man page has a section for every subcommand `vgrade --help` lists.
page="$prefix/share/man/man1/vgrade.1"
for name in $("$vgrade" --help | awk '/^Subcommands:/ {s = 1; next} s && /^[^ ]/ {s = 0}
                                       s && /^  [a-z]/ {print $1}'); do
  grep -q "^Usage: vgrade $name " "$page" || fail "man page has no 'Usage: vgrade $name'"
done
if command -v groff > /dev/null; then
  warnings=$(groff -man -Tutf8 -ww -z "$page" 2>&1)
  [[ -z "$warnings" ]] || fail "groff warns on vgrade.1: $warnings"
fi

# The consumer, found through the installed package only.
launcher_arg=()
[[ -n "$launcher" ]] && launcher_arg=("-DCMAKE_CXX_COMPILER_LAUNCHER=$launcher")
"$cmake" -S "$source/tests/install/consumer" -B "$work/consumer" \
    -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE="$build_type" "${launcher_arg[@]}" \
    > "$work/consumer-configure.log" || { cat "$work/consumer-configure.log"; fail "configure"; }
found=$(sed -n 's/^vgrade_DIR:PATH=//p' "$work/consumer/CMakeCache.txt")
[[ "$found" == "$prefix"/* ]] || fail "find_package found vgrade in '$found', not in $prefix"
"$cmake" --build "$work/consumer" > "$work/consumer-build.log" 2>&1 ||
  { cat "$work/consumer-build.log"; fail "consumer build"; }
consumer="$work/consumer/vgrade_consumer"
core_lib=$(ldd "$consumer" | awk '/libvgrade_core/ {print $3}')
[[ "$core_lib" == "$prefix"/* ]] || fail "consumer loads libvgrade_core from '$core_lib'"

mesh="$source/examples/emboss-wall/oak_leaf.stl"
job="$source/examples/graded-power/job.json"
"$consumer" "$mesh" "$job" > "$work/consumer.out"
cat "$work/consumer.out"
value() { sed -n "s/^$1 //p" "$work/consumer.out"; }
# A JSON number at the top level of a pretty-printed object (`  "key": 12,`).
json_value() { sed -n "s/^  \"$1\": \([-0-9.eE+]*\),\{0,1\}$/\1/p" "$2"; }

installed_headers=$(find "$prefix/include/vgrade" -name '*.hpp' | wc -l)
[[ "$(value headers)" == "$installed_headers" ]] ||
  fail "consumer compiled $(value headers) headers, $installed_headers installed"

"$vgrade" info --json "$mesh" > "$work/info.json"
[[ "$(value triangles)" == "$(json_value triangles "$work/info.json")" ]] ||
  fail "triangles: consumer $(value triangles), vgrade info $(json_value triangles "$work/info.json")"
awk -v a="$(value volume_mm3)" -v b="$(json_value volume_mm3 "$work/info.json")" \
    'BEGIN { d = a - b; if (d < 0) d = -d; exit !(b > 0 && d <= 1e-6 * b) }' ||
  fail "volume: consumer $(value volume_mm3), vgrade info $(json_value volume_mm3 "$work/info.json")"

# The modules: each installed one is loaded from beside its library in the prefix by the
# command that needs it. watched runs the installed vgrade with its loader's files logged;
# module_from_prefix NAME TITLE checks where the last watched run loaded libvgrade_NAME.so from.
watched() { rm -f "$work"/ld.*; LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" "$@"; }
module_from_prefix() {
  [[ -n "$(find "$prefix" -name "libvgrade_$1.so")" ]] || fail "not installed: libvgrade_$1.so"
  local loaded
  loaded=$(sed -n "s/.*file=\([^ ]*libvgrade_$1\.so\) .*/\1/p" "$work"/ld.* | head -n1)
  [[ "$loaded" == "$prefix"/* ]] || fail "installed vgrade loaded the $2 module from '$loaded'"
}
# The job ramps a field over a distance grid: the OpenVDB module (fields/vdb_module.hpp); the
# run maps neither the CGAL module nor GMP.
watched run "$job" -o "$work/run" --no-previews -q
module_from_prefix vdb OpenVDB
! grep -q 'file=[^ ]*\(libvgrade_cgal\|libgmp\)' "$work"/ld.* || fail "vgrade run mapped the CGAL module"
# A 3MF file: the 3MF module (io/project_3mf_module.hpp); a plain mesh maps neither it nor lib3MF.
watched info "$source/examples/3mf-project/project.3mf" > "$work/info3mf.txt"
module_from_prefix 3mf 3MF
watched info "$mesh" > /dev/null
! grep -q 'file=[^ ]*lib3MF' "$work"/ld.* || fail "vgrade info on $mesh mapped lib3MF"
# A repair: the CGAL module (repair/repair_module.hpp).
watched repair "$mesh" -o "$work/repaired.stl" -q
module_from_prefix cgal CGAL
# An EXR slice of the job's fields: the OpenEXR module (io/exr_module.hpp).
watched fields slice "$job" --plane z=5 --resolution 1 -o "$work/slice.exr" > /dev/null
module_from_prefix exr OpenEXR
# A PLY file: the PLY module (io/ply_module.hpp).
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' \
  > "$work/tri.ply"
watched info "$work/tri.ply" > /dev/null
module_from_prefix ply PLY
for key in layers segments_planned segments_graded; do
  expected=$(json_value "$key" "$work/run/report.json")
  [[ -n "$expected" && "$(value "$key")" == "$expected" ]] ||
    fail "$key: consumer '$(value "$key")', vgrade run's report.json '$expected'"
done
echo "test_install: OK ($installed_headers headers, prefix $prefix)"
