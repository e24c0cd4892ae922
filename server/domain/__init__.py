"""Pure rules of the domain: routing, navigation, assignment, robots and trips (no database)."""
