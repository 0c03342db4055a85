"""Grasp checkers (stage ``check``): does a hand grasp hold the object?"""
