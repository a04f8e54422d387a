"""Suite-wide settings: property-based tests draw the same examples on every run."""

from hypothesis import settings

# derandomized: the examples follow from each test's source, so a run is reproducible and
# CI cannot fail on an example no developer run has seen
settings.register_profile("deterministic", derandomize=True, database=None)
settings.load_profile("deterministic")
