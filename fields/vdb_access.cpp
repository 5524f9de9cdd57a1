#include "fields/vdb_access.hpp"

#include "fields/sdf_grid_impl.hpp"

namespace vgrade::fields {

openvdb::FloatGrid::ConstPtr openvdb_grid(const SdfGrid& grid) { return grid.impl().grid; }

openvdb::FloatGrid::ConstPtr openvdb_grid(const FieldSet& set, const std::string& name) {
  return openvdb_grid(set.sdf(name));
}

}  // namespace vgrade::fields
