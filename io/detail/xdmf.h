// SPDX-License-Identifier: MIT
// Private to io/: the XDMF sidecar that lets ParaView and VisIt open a run file's grain fields.
#pragma once

#include <string>

#include "io/run_file.h"

namespace cratersim::io::detail {

/// XDMF 3 document for the grain fields of `run` as stored by write_run_file in the HDF5 file
/// `h5_name` (the name the document uses to find it, relative to the sidecar's folder): one
/// Polyvertex grid each for /bed and /grains and a temporal collection for /snapshots, with the
/// attributes radius_m, velocity_m_s, angular_velocity_rad_s and material_id. Empty fields are
/// left out (XDMF readers refuse zero-sized data items).
std::string xdmf_document(const RunFile& run, const std::string& h5_name);

}  // namespace cratersim::io::detail
