"""Click commands, one module per area; ``dsgen.cli`` registers them on the ``dsgen`` group."""
