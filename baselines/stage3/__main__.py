from baselines.stage3.cli import main

main()
