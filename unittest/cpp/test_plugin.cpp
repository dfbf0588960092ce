// The plugin inside a real LAMMPS: load it through the library API and check that
// every style is registered and that loading prints no warning.
#include "library.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace {

void *open_lammps()
{
  const char *args[] = {"sphdi_test", "-log", "none", "-nocite", "-screen", "none"};
  return lammps_open_no_mpi(6, const_cast<char **>(args), nullptr);
}

TEST(Plugin, LoadsWithoutWarning)
{
  const char *log    = "test_plugin_load.log";
  const char *args[] = {"sphdi_test", "-log", log, "-nocite", "-screen", "none"};
  void *lmp          = lammps_open_no_mpi(6, const_cast<char **>(args), nullptr);
  ASSERT_NE(lmp, nullptr);
  lammps_command(lmp, "plugin load " SPHDI_PLUGIN_FILE);
  lammps_close(lmp);
  FILE *fp = fopen(log, "r");
  ASSERT_NE(fp, nullptr);
  std::string text;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), fp)) > 0) text.append(buf, n);
  fclose(fp);
  // first test of the process: the real load (later instances "restore" it)
  EXPECT_NE(text.find("Loading plugin: SPH-DI pair style disph"), std::string::npos) << text;
  EXPECT_EQ(text.find("WARNING"), std::string::npos) << text;
  EXPECT_EQ(text.find("compiled for LAMMPS version"), std::string::npos) << text;
}

TEST(Plugin, RegistersAllStyles)
{
  void *lmp = open_lammps();
  ASSERT_NE(lmp, nullptr);
  lammps_command(lmp, "plugin load " SPHDI_PLUGIN_FILE);
  EXPECT_EQ(lammps_has_error(lmp), 0);
  EXPECT_TRUE(lammps_has_style(lmp, "pair", "disph"));
  EXPECT_TRUE(lammps_has_style(lmp, "fix", "disph/h"));
  EXPECT_TRUE(lammps_has_style(lmp, "fix", "disph/dt"));
  EXPECT_TRUE(lammps_has_style(lmp, "fix", "disph/kdk"));
  EXPECT_TRUE(lammps_has_style(lmp, "fix", "disph/cosmo"));
  EXPECT_TRUE(lammps_has_style(lmp, "compute", "disph/atom"));
  EXPECT_TRUE(lammps_has_style(lmp, "pair", "grav/cut"));
  EXPECT_TRUE(lammps_has_style(lmp, "pair", "grav/long"));
  // the built-in SPH package we compare against is there too
  EXPECT_TRUE(lammps_has_style(lmp, "pair", "sph/idealgas"));
  lammps_close(lmp);
}

// a small uniform gas: pair disph runs and conserves momentum exactly
TEST(Plugin, UniformGasRuns)
{
  void *lmp = open_lammps();
  ASSERT_NE(lmp, nullptr);
  lammps_command(lmp, "plugin load " SPHDI_PLUGIN_FILE);
  lammps_commands_string(lmp, "units lj\n"
                              "atom_style sph\n"
                              "lattice sc 1.0\n"
                              "region box block 0 6 0 6 0 6\n"
                              "create_box 1 box\n"
                              "create_atoms 1 box\n"
                              "mass 1 1.0\n"
                              "set type 1 sph/e 1.5\n"
                              "set type 1 sph/rho 1.0\n"
                              "velocity all create 0.1 4928459 dist gaussian\n"
                              "pair_style disph disph\n"
                              "pair_coeff * * 1.6666666666666667\n"
                              "fix h all disph/h 50\n"
                              "fix integrate all sph\n"
                              "timestep 0.01\n"
                              "run 5 post no\n");
  ASSERT_EQ(lammps_has_error(lmp), 0);
  auto natoms = static_cast<int>(lammps_get_natoms(lmp));
  EXPECT_EQ(natoms, 216);
  auto **f      = static_cast<double **>(lammps_extract_atom(lmp, "f"));
  double sum[3] = {0, 0, 0}, asum = 0;
  for (int i = 0; i < natoms; i++)
    for (int k = 0; k < 3; k++) {
      sum[k] += f[i][k];
      asum += std::abs(f[i][k]);
    }
  ASSERT_GT(asum, 0.0);
  for (double s : sum) EXPECT_LT(std::abs(s), 1e-12 * asum);
  lammps_close(lmp);
}

}    // namespace
