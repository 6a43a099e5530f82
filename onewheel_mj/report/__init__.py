"""Outputs: text tables (:mod:`.tables`) and the paper's figures as PNG (:mod:`.plots`)."""
