from baselines.analysis.cli import main

main()
