"""step stage."""
