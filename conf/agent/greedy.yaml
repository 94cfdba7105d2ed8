# The valid action with the largest immediate reward (exact, from the similarity rule's scores);
# ties go to the lowest action index.
_target_: assemblycomplete.agents.GreedyAgent
