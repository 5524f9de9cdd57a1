#pragma once
/// \file vdb_access.hpp
/// Adapter for io/ (VDB and EXR export): the OpenVDB grid behind a distance field. Includes
/// OpenVDB (slow to compile); include it only in .cpp files that write grids.

#include <string>

#include <openvdb/openvdb.h>

#include "fields/field_set.hpp"
#include "fields/sdf_grid.hpp"

namespace vgrade::fields {

/// The read-only grid (world = job frame, mm; named after the part). Shares ownership.
openvdb::FloatGrid::ConstPtr openvdb_grid(const SdfGrid& grid);

/// The grid of part `name` in `set`; throws InputError when there is none.
openvdb::FloatGrid::ConstPtr openvdb_grid(const FieldSet& set, const std::string& name);

}  // namespace vgrade::fields
