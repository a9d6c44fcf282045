"""Prints the RGB (eta, k) that Mitsuba 3's RGB variants use for its named conductor
materials, as the Rust table `CONDUCTOR_PRESETS` in src/scene/surface.rs.

    python scripts/mitsuba_presets/conductors.py      # needs `pip install mitsuba==3.9.1`

Each preset is loaded as `conductor` with `material=NAME` in the `scalar_rgb` variant and
its parameters read back with `mi.traverse` (Mitsuba reduces the tabulated spectra to RGB
when it loads the plugin).
"""

import mitsuba as mi

NAMES = [
    "none", "a-C", "Ag", "Al", "AlAs", "AlSb", "Au", "Be", "Cr", "CsI",
    "Cu", "Cu2O", "CuO", "d-C", "Hg", "HgTe", "Ir", "K", "Li", "MgO",
    "Mo", "Na_palik", "Nb", "Ni_palik", "Rh", "Se", "SiC", "SnTe", "Ta", "Te",
    "ThF4", "TiC", "TiN", "TiO2", "VC", "VN", "V", "W",
]  # the list in Mitsuba 3's `conductor` documentation


def rgb(params, key):
    v = params[key]
    try:
        return [float(v[0]), float(v[1]), float(v[2])]
    except TypeError:
        return [float(v)] * 3


def main():
    mi.set_variant("scalar_rgb")
    print(f"// Mitsuba {mi.__version__} scalar_rgb")
    for name in NAMES:
        try:
            p = mi.traverse(mi.load_dict({"type": "conductor", "material": name}))
        except Exception as e:  # a name this Mitsuba version does not know
            print(f"// {name}: {e}".splitlines()[0])
            continue
        eta, k = rgb(p, "eta.value"), rgb(p, "k.value")
        f = lambda c: ", ".join(f"{x:.6}" for x in c)
        print(f'    ("{name}", [{f(eta)}], [{f(k)}]),')


if __name__ == "__main__":
    main()
