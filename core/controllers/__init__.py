"""Self-organising controllers: one module per learning rule, each a pure rule plus its state."""
