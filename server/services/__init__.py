"""Use cases of the dispatch server: keyword-only functions raising domain errors."""
