# tests for mpc
