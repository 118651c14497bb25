from baselines.stage2.cli import main

main()
