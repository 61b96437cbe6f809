"""The project's progress bar (it lives in amslam_common.progress, shared by every long command)."""

from amslam_common.progress import Progress

__all__ = ['Progress']
