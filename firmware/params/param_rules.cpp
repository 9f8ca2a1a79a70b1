#include "firmware/params/param_rules.hpp"

#include "firmware/app/cell_config_check.hpp"

namespace bf::params {

Fault validate(const ParamSet& p) {
  if (p.canopen.node_id < 1 || p.canopen.node_id > 127) return Fault::InvalidParameter;
  return app::validate(p.cell);
}

}  // namespace bf::params
