"""The SQL of the services: queries and statements over the server's tables."""
