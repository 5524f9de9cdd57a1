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

# The job ramps a field over a distance grid: the installed vgrade_fields loads the OpenVDB
# module (fields/vdb_module.hpp) from beside itself in the prefix.
[[ -n "$(find "$prefix" -name libvgrade_vdb.so)" ]] || fail "not installed: libvgrade_vdb.so"
LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" run "$job" -o "$work/run" --no-previews -q
loaded_vdb=$(sed -n 's/.*file=\([^ ]*libvgrade_vdb\.so\) .*/\1/p' "$work"/ld.* | head -n1)
[[ "$loaded_vdb" == "$prefix"/* ]] || fail "installed vgrade loaded the OpenVDB module from '$loaded_vdb'"
! grep -q 'file=[^ ]*\(libvgrade_cgal\|libgmp\)' "$work"/ld.* || fail "vgrade run mapped the CGAL module"
# A 3MF file: the installed vgrade_io loads the 3MF module (io/project_3mf_module.hpp) from
# beside itself in the prefix; a plain mesh maps neither it nor lib3MF.
[[ -n "$(find "$prefix" -name libvgrade_3mf.so)" ]] || fail "not installed: libvgrade_3mf.so"
rm -f "$work"/ld.*
LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" info "$source/examples/3mf-project/project.3mf" \
  > "$work/info3mf.txt"
loaded_3mf=$(sed -n 's/.*file=\([^ ]*libvgrade_3mf\.so\) .*/\1/p' "$work"/ld.* | head -n1)
[[ "$loaded_3mf" == "$prefix"/* ]] || fail "installed vgrade loaded the 3MF module from '$loaded_3mf'"
rm -f "$work"/ld.*
LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" info "$mesh" > /dev/null
! grep -q 'file=[^ ]*lib3MF' "$work"/ld.* || fail "vgrade info on $mesh mapped lib3MF"
# A repair: the installed vgrade_repair loads the CGAL module (repair/repair_module.hpp) from
# beside itself in the prefix (the job's run above mapped neither it nor GMP).
[[ -n "$(find "$prefix" -name libvgrade_cgal.so)" ]] || fail "not installed: libvgrade_cgal.so"
rm -f "$work"/ld.*
LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" repair "$mesh" -o "$work/repaired.stl" -q
loaded_cgal=$(sed -n 's/.*file=\([^ ]*libvgrade_cgal\.so\) .*/\1/p' "$work"/ld.* | head -n1)
[[ "$loaded_cgal" == "$prefix"/* ]] || fail "installed vgrade loaded the CGAL module from '$loaded_cgal'"
# An EXR slice of the job's fields: the OpenEXR module (io/exr_module.hpp), from the prefix.
[[ -n "$(find "$prefix" -name libvgrade_exr.so)" ]] || fail "not installed: libvgrade_exr.so"
rm -f "$work"/ld.*
LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" fields slice "$job" --plane z=5 \
  --resolution 1 -o "$work/slice.exr" > /dev/null
loaded_exr=$(sed -n 's/.*file=\([^ ]*libvgrade_exr\.so\) .*/\1/p' "$work"/ld.* | head -n1)
[[ "$loaded_exr" == "$prefix"/* ]] || fail "installed vgrade loaded the OpenEXR module from '$loaded_exr'"
# A PLY file: the PLY module (io/ply_module.hpp), from the prefix.
[[ -n "$(find "$prefix" -name libvgrade_ply.so)" ]] || fail "not installed: libvgrade_ply.so"
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' \
  > "$work/tri.ply"
rm -f "$work"/ld.*
LD_DEBUG=files LD_DEBUG_OUTPUT="$work/ld" "$vgrade" info "$work/tri.ply" > /dev/null
loaded_ply=$(sed -n 's/.*file=\([^ ]*libvgrade_ply\.so\) .*/\1/p' "$work"/ld.* | head -n1)
[[ "$loaded_ply" == "$prefix"/* ]] || fail "installed vgrade loaded the PLY module from '$loaded_ply'"
for key in layers segments_planned segments_graded; do
  expected=$(json_value "$key" "$work/run/report.json")
  [[ -n "$expected" && "$(value "$key")" == "$expected" ]] ||
    fail "$key: consumer '$(value "$key")', vgrade run's report.json '$expected'"
done
echo "test_install: OK ($installed_headers headers, prefix $prefix)"
