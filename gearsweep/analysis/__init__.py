"""Analyses grouped by the question they answer: motion classification, intervals of a sweep."""
