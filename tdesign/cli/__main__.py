from tdesign.cli import main

main()
