"""Environments: the cart-delivery domain of Sec. 3.2.1 (cart_delivery.py), the taxi of Sec. 3.4.5."""
