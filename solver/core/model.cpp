#include "core/model.hpp"

#include <cmath>

#include "util/errors.hpp"

namespace demlab::dem {

void Model::validate() const {
  if (!materials.finalized()) throw InputError("model: material table not finalized");
  if (!(dt > 0.0) || !std::isfinite(dt)) throw InputError(range_message("model", "time_step", dt, "must be > 0 s"));
  if (!(skin > 0.0) || !std::isfinite(skin)) throw InputError(range_message("model", "skin", skin, "must be > 0 m"));
  for (const auto& w : walls) {
    if (w.material < 0 || w.material >= materials.size())
      throw InputError("wall '" + w.name + "': unknown material");
    if (std::fabs(w.normal.norm() - 1.0) > 1e-12) throw InputError("wall '" + w.name + "': normal is not a unit vector");
  }
  if (foundation.enabled) {
    const auto& f = foundation;
    if (f.material < 0 || f.material >= materials.size()) throw InputError("foundation: unknown material");
    if (!(f.width > 0)) throw InputError(range_message("foundation", "width", f.width, "must be > 0 m"));
    if (!(f.y_max > f.y_min)) throw InputError("foundation: y_max must exceed y_min");
    if (!(f.height > 0)) throw InputError(range_message("foundation", "height", f.height, "must be > 0 m"));
    if (!(f.mass >= 0)) throw InputError(range_message("foundation", "mass", f.mass, "must be >= 0 kg"));
    if (f.control == FoundationControl::kDeadLoad && !(f.mass > 0))
      throw InputError(range_message("foundation", "mass", f.mass, "must be > 0 kg for control = \"dead_load\""));
    if (f.control == FoundationControl::kServo) {
      if (!(f.servo_gain > 0)) throw InputError(range_message("foundation", "servo_gain", f.servo_gain, "must be > 0 m/(s N)"));
      if (!(f.servo_vmax > 0)) throw InputError(range_message("foundation", "servo_vmax", f.servo_vmax, "must be > 0 m/s"));
      // LIGGGHTS enforces vel_max < skin/(2 dt) so the mesh cannot outrun the neighbour lists
      if (!(f.servo_vmax < skin / (2.0 * dt)))
        throw InputError(range_message("foundation", "servo_vmax", f.servo_vmax,
                                       "must be < skin/(2 dt) = " + std::to_string(skin / (2 * dt)) + " m/s"));
    }
  }
}

}  // namespace demlab::dem
