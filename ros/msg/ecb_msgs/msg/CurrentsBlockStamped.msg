Header header
CurrentsBlock block 
