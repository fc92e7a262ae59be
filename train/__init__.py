"""Command-line programs: training SB3 agents and evaluating any policy on the EBVS tasks."""
