/* SPH-DI plugin entry point: registers every style of the package with LAMMPS. */
#include "sphdi_plugin_abi.h"

#include "compute_disph_atom.h"
#include "fix_disph_cosmo.h"
#include "fix_disph_dt.h"
#include "fix_disph_h.h"
#include "fix_disph_kdk.h"
#include "pair_disph.h"
#include "pair_grav_cut.h"
#include "pair_grav_long.h"

using namespace LAMMPS_NS;

namespace {
void *create_pair_disph(void *lmp)
{
  return new PairDISPH(static_cast<LAMMPS *>(lmp));
}
void *create_pair_grav_cut(void *lmp)
{
  return new PairGravCut(static_cast<LAMMPS *>(lmp));
}
void *create_pair_grav_long(void *lmp)
{
  return new PairGravLong(static_cast<LAMMPS *>(lmp));
}
void *create_fix_disph_h(void *lmp, int narg, char **arg)
{
  return new FixDISPHH(static_cast<LAMMPS *>(lmp), narg, arg);
}
void *create_fix_disph_dt(void *lmp, int narg, char **arg)
{
  return new FixDISPHDt(static_cast<LAMMPS *>(lmp), narg, arg);
}
void *create_fix_disph_kdk(void *lmp, int narg, char **arg)
{
  return new FixDISPHKDK(static_cast<LAMMPS *>(lmp), narg, arg);
}
void *create_fix_disph_cosmo(void *lmp, int narg, char **arg)
{
  return new FixDISPHCosmo(static_cast<LAMMPS *>(lmp), narg, arg);
}
void *create_compute_disph_atom(void *lmp, int narg, char **arg)
{
  return new ComputeDISPHAtom(static_cast<LAMMPS *>(lmp), narg, arg);
}
// every style of the package: pair styles are made by factory1, fixes and computes
// by factory2 (the creator union of the plugin ABI)
struct Style {
  const char *kind, *name, *info;
  sphdi_plugin_factory1 *factory1;
  sphdi_plugin_factory2 *factory2;
};
const Style STYLES[] = {
    {"pair", "disph", "SPH-DI pair style disph (DISPH / grad-h SPH)", &create_pair_disph, nullptr},
    {"pair", "grav/cut", "SPH-DI pair style grav/cut (softened gravity, direct sum)",
     &create_pair_grav_cut, nullptr},
    {"pair", "grav/long", "SPH-DI pair style grav/long (softened gravity, real space of kspace)",
     &create_pair_grav_long, nullptr},
    {"fix", "disph/h", "SPH-DI fix disph/h (smoothing lengths and SPH sums)", nullptr,
     &create_fix_disph_h},
    {"fix", "disph/dt", "SPH-DI fix disph/dt (CFL time step)", nullptr, &create_fix_disph_dt},
    {"fix", "disph/kdk",
     "SPH-DI fix disph/kdk (kick-drift-kick integrator, individual power-of-two time steps)",
     nullptr, &create_fix_disph_kdk},
    {"fix", "disph/cosmo", "SPH-DI fix disph/cosmo (comoving integrator of an expanding box)",
     nullptr, &create_fix_disph_cosmo},
    {"compute", "disph/atom", "SPH-DI compute disph/atom (per-particle SPH state)", nullptr,
     &create_compute_disph_atom},
};
}    // namespace

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_style = reinterpret_cast<sphdi_plugin_regfunc>(regfunc);
  sphdi_plugin_t plugin;
  plugin.version = SPHDI_LAMMPS_VERSION;
  plugin.author  = "SPH-DI developers";
  plugin.handle  = handle;
  for (const Style &style : STYLES) {
    plugin.style = style.kind;
    plugin.name  = style.name;
    plugin.info  = style.info;
    if (style.factory1)
      plugin.creator.v1 = style.factory1;
    else
      plugin.creator.v2 = style.factory2;
    register_style(&plugin, lmp);
  }
}
