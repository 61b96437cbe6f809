from setuptools import find_packages, setup

package_name = 'amslam_learning'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='The simulator side of the learning pipeline: the commands that render datasets from the ALFRED replica or run models in the simulator (no nodes).',
    license='Apache-2.0',
)
