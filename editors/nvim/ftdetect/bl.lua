vim.filetype.add({ extension = { bl = "bl" } })
