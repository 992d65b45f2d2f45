"""Errors of the campaign layer."""

from drumflow_base.errors import DrumflowError


class CampaignError(DrumflowError):
    """A campaign config that cannot be turned into cases, or inputs that cannot be fitted together."""
