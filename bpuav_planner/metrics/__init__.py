"""Quality indicators: exact hypervolume, per-party normalised HV, meanHV / MPHV, IGD / GD (docs/algorithms.md §7)."""
from bpuav_planner.metrics.hypervolume import (
                                               ZERO_RANGE_RULES,
                                               hypervolume,
                                               hypervolume_2d,
                                               mean_hv,
                                               mean_of_parties,
                                               min_hv,
                                               min_of_parties,
                                               normalised_hv,
                                               party_hypervolumes,
)
from bpuav_planner.metrics.igd import igd_gd

__all__ = ['ZERO_RANGE_RULES', 'hypervolume', 'hypervolume_2d', 'normalised_hv', 'party_hypervolumes',
           'mean_hv', 'min_hv', 'mean_of_parties', 'min_of_parties', 'igd_gd']
