"""The HTTP API of the studio (FastAPI) and the guards in front of it."""
