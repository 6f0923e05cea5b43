"""Tests of robostar_sim."""
