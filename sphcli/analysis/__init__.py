"""Post-processing of run files: energy decay and budget, vorticity, radial particle density,
kernel properties and figures (SPEC §4, §7, §8, §9).

Everything here reads only a run directory (`sphcli.runfile.open_run`) and never the solver's
memory. Modules:

* `energy`     decay-rate fits (SPEC §9, both methods) and the energy budget (SPEC part 0)
* `vorticity`  first-order corrected velocity gradients and vorticity (SPEC §7)
* `rdf`        radial particle density function and clustering index (SPEC §8)
* `kernelprops` kernel property table and Fourier spectra (SPEC §4)
* `plots`      matplotlib figures (Agg backend, imported lazily)
* `pairs`, `geometry`  neighbour pairs (cKDTree) and free-surface depth helpers
"""


class AnalysisError(Exception):
    """An analysis that cannot be done as asked; the message is one line."""
