"""File formats: map.txt, world files, OUTPUT.txt, atomic writes, summaries; no simulator."""
