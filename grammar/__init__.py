# Makes the grammar folder installable as the resource package `tal.grammar`.
