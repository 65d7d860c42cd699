# World simulator. Owned by issue 4.
