"""The project's progress bar (it lives in amslam_sim.progress, shared by every long command)."""

from amslam_sim.progress import Progress

__all__ = ['Progress']
