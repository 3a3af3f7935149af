# tests for server/
