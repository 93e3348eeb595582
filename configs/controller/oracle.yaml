description: Ground-truth upper bound and harness check (moves using the true poses, then pushes down).
