// Placeholder: filled in with the study runner (issue: study runner and regime map).
