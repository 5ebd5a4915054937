# Error: nothing but a comment.
