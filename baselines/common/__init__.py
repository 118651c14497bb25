"""Helpers below every stage of the pipeline (files, paths); nothing here imports a stage."""
