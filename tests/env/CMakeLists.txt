# tests for env/
