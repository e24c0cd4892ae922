"""The agent programs shipped with Hermes (hermes.asl, the mail robot's)."""
