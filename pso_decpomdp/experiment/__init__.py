"""The experiment: the command's config schemas, validation, building, running the
trials and writing their results."""
