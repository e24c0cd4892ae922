"""The only SQL of the server: one module per table or aggregate, plain statements that run on
SQLite and PostgreSQL alike (the services load, apply a rule, store here, and commit once)."""
