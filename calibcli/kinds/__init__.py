"""Measurement kinds: what a campaign's rows observe, as residual blocks identify can stack."""

from .base import CHI_MEDIAN, MeasurementKind, ResidualBlock
from .campaign import Campaign
from .tracker import TrackerPoints

__all__ = ["CHI_MEDIAN", "Campaign", "MeasurementKind", "ResidualBlock", "TrackerPoints"]
