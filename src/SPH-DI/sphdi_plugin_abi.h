/* SPH-DI: the LAMMPS plugin ABI, declared here because the PyPI wheel does not
   ship lammpsplugin.h. The layout is the one LAMMPS' PLUGIN package reads
   (plugin.cpp: plugin_load/plugin_register); keep it field for field. */
#ifndef SPHDI_PLUGIN_ABI_H
#define SPHDI_PLUGIN_ABI_H

extern "C" {
typedef void *(sphdi_plugin_factory1) (void *);    // Pair *f(LAMMPS *)
typedef void *(sphdi_plugin_factory2) (void *, int,
                                       char **);    // Fix/Compute *f(LAMMPS *, narg, arg)

typedef struct {
  const char *version;    // LAMMPS version the plugin was built for, e.g. "22 Jul 2025"
  const char *style;      // "pair", "fix", "compute", ...
  const char *name;       // style name used in input scripts
  const char *info;
  const char *author;
  union {
    sphdi_plugin_factory1 *v1;
    sphdi_plugin_factory2 *v2;
  } creator;
  void *handle;
} sphdi_plugin_t;

typedef void (*sphdi_plugin_regfunc)(sphdi_plugin_t *, void *);

// entry point LAMMPS looks up by name after dlopen()
void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
