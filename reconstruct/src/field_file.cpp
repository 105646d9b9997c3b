// The colour field as a file (attributes.h, write_field_file): the FloatGrid "density" with the
// world transform of the local voxel frame, for volume rendering or inspection in Houdini.
#include <openvdb/io/File.h>

#include "attributes.h"
#include "tait/atomic_file.h"

namespace tait::reconstruct::detail {

void write_field_file(const std::string& path, Field& field, const Prepared& p) {
  openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(p.voxel);
  xform->postTranslate(
      openvdb::Vec3d(double(p.anchor[0]), double(p.anchor[1]), double(p.anchor[2])) * p.voxel);
  field.colour->setTransform(xform);
  field.colour->setGridClass(openvdb::GRID_FOG_VOLUME);
  write_atomically(path, [&](const std::string& temporary) {
    openvdb::io::File file(temporary);
    file.write({field.colour});
    file.close();
  });
}

} // namespace tait::reconstruct::detail
