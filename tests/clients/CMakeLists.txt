# tests for clients/
