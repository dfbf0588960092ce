// The energy and force-time constants of LAMMPS' eight unit styles (mvv2e and
// ftm2v of update.cpp, as the wheel's LAMMPS sets them), for the unit-conversion tests.
#ifndef SPHDI_TEST_LAMMPS_UNIT_STYLES_H
#define SPHDI_TEST_LAMMPS_UNIT_STYLES_H

#include <string>
#include <vector>

struct UnitStyle {
  std::string name;
  double mvv2e, ftm2v;
};

inline const std::vector<UnitStyle> LAMMPS_UNIT_STYLES = {
    {"lj", 1.0, 1.0},
    {"real", 2390.0573615334906, 0.00041839999997254776},
    {"metal", 0.00010364269, 9648.533823273016},
    {"si", 1.0, 1.0},
    {"cgs", 1.0, 1.0},
    {"electron", 1.06657236, 0.937582899},
    {"micro", 1.0, 1.0},
    {"nano", 1.0, 1.0},
};

#endif
