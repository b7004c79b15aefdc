"""The shipped worlds as MJCF terrain files with sidecars; a package so they install as data."""
