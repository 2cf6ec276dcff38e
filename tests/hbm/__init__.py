"""Tests of texstab.hbm."""
