"""road"""
