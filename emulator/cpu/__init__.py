"""CPU cores: the 8086 (Unicorn, with a data-sheet cycle model) and the 8085."""
